//! A compact, non-self-describing binary serde format for state files.
//!
//! Little-endian fixed-width integers and floats (exact bit patterns), `u8` booleans and
//! option tags, `u32` enum variant indices, `u64` lengths before sequences, maps, strings and
//! byte strings; structs and tuples are their fields in order with no framing. The reader
//! never trusts a length: a sequence that claims more elements than bytes remain is rejected
//! before anything is allocated, so no byte string makes it panic or allocate unboundedly.

use serde::de::{self, DeserializeSeed, IntoDeserializer, Visitor};
use serde::ser::{self, Serialize};

/// A decoding or encoding failure, with the payload offset where it happened.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("at payload byte {offset}: {message}")]
pub struct CodecError {
    /// Byte offset into the payload (0 for encoding errors).
    pub offset: usize,
    /// What went wrong (serde's message).
    pub message: String,
}

impl ser::Error for CodecError {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        CodecError {
            offset: 0,
            message: msg.to_string(),
        }
    }
}

impl de::Error for CodecError {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        CodecError {
            offset: usize::MAX,
            message: msg.to_string(),
        }
    }
}

/// Encodes `value` into bytes.
pub fn to_bytes<T: Serialize + ?Sized>(value: &T) -> Result<Vec<u8>, CodecError> {
    let mut out = Encoder {
        out: Vec::new(),
        trace: None,
    };
    value.serialize(&mut out)?;
    Ok(out.out)
}

/// Decodes a `T` from all of `bytes` (trailing bytes are an error).
pub fn from_bytes<'de, T: serde::Deserialize<'de>>(bytes: &'de [u8]) -> Result<T, CodecError> {
    let mut d = Decoder { bytes, pos: 0 };
    let value = T::deserialize(&mut d).map_err(|e| d.locate(e))?;
    if d.pos != bytes.len() {
        return Err(CodecError {
            offset: d.pos,
            message: format!("{} trailing bytes", bytes.len() - d.pos),
        });
    }
    Ok(value)
}

/// Decodes one value with a seed from `bytes[*pos..]`, advancing `pos`.
pub fn decode_seed<'de, S: DeserializeSeed<'de>>(
    bytes: &'de [u8],
    pos: &mut usize,
    seed: S,
) -> Result<S::Value, CodecError> {
    let mut d = Decoder { bytes, pos: *pos };
    let value = seed.deserialize(&mut d).map_err(|e| d.locate(e))?;
    *pos = d.pos;
    Ok(value)
}

/// Decodes one value from `bytes[*pos..]` with a function that drives the [`Decoder`]
/// itself (for layouts that need checks serde visitors cannot make, such as the hecs world),
/// advancing `pos`. Errors raised without an offset get the decoder's position.
pub fn decode_with<'de, T, F>(bytes: &'de [u8], pos: &mut usize, f: F) -> Result<T, CodecError>
where
    F: FnOnce(&mut Decoder<'de>) -> Result<T, CodecError>,
{
    let mut d = Decoder { bytes, pos: *pos };
    let value = f(&mut d).map_err(|e| d.locate(e))?;
    *pos = d.pos;
    Ok(value)
}

/// Encodes one value with a custom serializer function onto `out`.
pub fn encode_with<F>(out: &mut Vec<u8>, f: F) -> Result<(), CodecError>
where
    F: for<'a> FnOnce(&'a mut Encoder) -> Result<(), CodecError>,
{
    let mut enc = Encoder {
        out: std::mem::take(out),
        trace: None,
    };
    let result = f(&mut enc);
    *out = enc.out;
    result
}

/// What kind of number a [`Scalar`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScalarKind {
    /// A `bool` (one byte, 0 or 1).
    Bool,
    /// An unsigned integer of this many bytes (`char` is a 4-byte one).
    Unsigned(u8),
    /// A signed integer of this many bytes.
    Signed(u8),
    /// An `f32`.
    F32,
    /// An `f64`.
    F64,
    /// The `u64` length before a sequence, map, string or byte string.
    Len,
    /// The `u32` index of an enum variant.
    Variant,
    /// The option tag byte (0 none, 1 some).
    Tag,
}

/// One number in an encoded value: where it is and what it means. Written by
/// [`encode_traced`] for structural mutation of state files (the crafted-state tests) and
/// for pointing at a byte of a payload.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Scalar {
    /// Byte offset of its first byte.
    pub offset: usize,
    /// Its kind (and so its width).
    pub kind: ScalarKind,
    /// The struct names and field names leading to it, joined by `.` (sequence elements
    /// and tuple positions add nothing), e.g. `OctreeIndex.node_keys`.
    pub path: String,
}

impl ScalarKind {
    /// Width in bytes.
    pub fn width(self) -> usize {
        match self {
            ScalarKind::Bool | ScalarKind::Tag => 1,
            ScalarKind::Unsigned(n) | ScalarKind::Signed(n) => usize::from(n),
            ScalarKind::F32 | ScalarKind::Variant => 4,
            ScalarKind::F64 | ScalarKind::Len => 8,
        }
    }
}

/// Encodes `value` onto `out` like [`encode_with`] and returns every number written, with
/// offsets into `out` and paths starting at `root`. The bytes are exactly those of the
/// untraced encoding.
pub fn encode_traced<T: Serialize + ?Sized>(
    out: &mut Vec<u8>,
    root: &'static str,
    value: &T,
) -> Result<Vec<Scalar>, CodecError> {
    let mut enc = Encoder {
        out: std::mem::take(out),
        trace: Some(Trace {
            path: vec![root],
            scalars: Vec::new(),
        }),
    };
    let result = value.serialize(&mut enc);
    *out = enc.out;
    result?;
    Ok(enc.trace.map(|t| t.scalars).unwrap_or_default())
}

struct Trace {
    path: Vec<&'static str>,
    scalars: Vec<Scalar>,
}

/// The writer half (a serde `Serializer`).
pub struct Encoder {
    out: Vec<u8>,
    trace: Option<Trace>,
}

impl Encoder {
    fn variant(&mut self, index: u32) {
        self.note(ScalarKind::Variant);
        self.out.extend_from_slice(&index.to_le_bytes());
    }

    fn len(&mut self, n: usize) {
        self.note(ScalarKind::Len);
        self.out.extend_from_slice(&(n as u64).to_le_bytes());
    }

    /// Records a scalar about to be written at the current end of the output.
    fn note(&mut self, kind: ScalarKind) {
        if let Some(trace) = self.trace.as_mut() {
            trace.scalars.push(Scalar {
                offset: self.out.len(),
                kind,
                path: trace.path.join("."),
            });
        }
    }

    fn push_path(&mut self, name: &'static str) {
        if let Some(trace) = self.trace.as_mut() {
            trace.path.push(name);
        }
    }

    fn pop_path(&mut self) {
        if let Some(trace) = self.trace.as_mut() {
            trace.path.pop();
        }
    }
}

type Ok = Result<(), CodecError>;

impl ser::Serializer for &mut Encoder {
    type Ok = ();
    type Error = CodecError;
    type SerializeSeq = Self;
    type SerializeTuple = Self;
    type SerializeTupleStruct = Self;
    type SerializeTupleVariant = Self;
    type SerializeMap = Self;
    type SerializeStruct = Self;
    type SerializeStructVariant = Self;

    fn is_human_readable(&self) -> bool {
        false
    }
    fn serialize_bool(self, v: bool) -> Ok {
        self.note(ScalarKind::Bool);
        self.out.push(u8::from(v));
        Ok(())
    }
    fn serialize_i8(self, v: i8) -> Ok {
        self.note(ScalarKind::Signed(1));
        self.out.extend_from_slice(&v.to_le_bytes());
        Ok(())
    }
    fn serialize_i16(self, v: i16) -> Ok {
        self.note(ScalarKind::Signed(2));
        self.out.extend_from_slice(&v.to_le_bytes());
        Ok(())
    }
    fn serialize_i32(self, v: i32) -> Ok {
        self.note(ScalarKind::Signed(4));
        self.out.extend_from_slice(&v.to_le_bytes());
        Ok(())
    }
    fn serialize_i64(self, v: i64) -> Ok {
        self.note(ScalarKind::Signed(8));
        self.out.extend_from_slice(&v.to_le_bytes());
        Ok(())
    }
    fn serialize_i128(self, v: i128) -> Ok {
        self.note(ScalarKind::Signed(16));
        self.out.extend_from_slice(&v.to_le_bytes());
        Ok(())
    }
    fn serialize_u8(self, v: u8) -> Ok {
        self.note(ScalarKind::Unsigned(1));
        self.out.push(v);
        Ok(())
    }
    fn serialize_u16(self, v: u16) -> Ok {
        self.note(ScalarKind::Unsigned(2));
        self.out.extend_from_slice(&v.to_le_bytes());
        Ok(())
    }
    fn serialize_u32(self, v: u32) -> Ok {
        self.note(ScalarKind::Unsigned(4));
        self.out.extend_from_slice(&v.to_le_bytes());
        Ok(())
    }
    fn serialize_u64(self, v: u64) -> Ok {
        self.note(ScalarKind::Unsigned(8));
        self.out.extend_from_slice(&v.to_le_bytes());
        Ok(())
    }
    fn serialize_u128(self, v: u128) -> Ok {
        self.note(ScalarKind::Unsigned(16));
        self.out.extend_from_slice(&v.to_le_bytes());
        Ok(())
    }
    fn serialize_f32(self, v: f32) -> Ok {
        self.note(ScalarKind::F32);
        self.out.extend_from_slice(&v.to_bits().to_le_bytes());
        Ok(())
    }
    fn serialize_f64(self, v: f64) -> Ok {
        self.note(ScalarKind::F64);
        self.out.extend_from_slice(&v.to_bits().to_le_bytes());
        Ok(())
    }
    fn serialize_char(self, v: char) -> Ok {
        self.note(ScalarKind::Unsigned(4));
        self.out.extend_from_slice(&u32::from(v).to_le_bytes());
        Ok(())
    }
    fn serialize_str(self, v: &str) -> Ok {
        self.serialize_bytes(v.as_bytes())
    }
    fn serialize_bytes(self, v: &[u8]) -> Ok {
        self.len(v.len());
        self.out.extend_from_slice(v);
        Ok(())
    }
    fn serialize_none(self) -> Ok {
        self.note(ScalarKind::Tag);
        self.out.push(0);
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> Ok {
        self.note(ScalarKind::Tag);
        self.out.push(1);
        value.serialize(self)
    }
    fn serialize_unit(self) -> Ok {
        Ok(())
    }
    fn serialize_unit_struct(self, _: &'static str) -> Ok {
        Ok(())
    }
    fn serialize_unit_variant(self, _: &'static str, index: u32, _: &'static str) -> Ok {
        self.variant(index);
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(self, name: &'static str, value: &T) -> Ok {
        self.push_path(name);
        let result = value.serialize(&mut *self);
        self.pop_path();
        result
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        index: u32,
        _: &'static str,
        value: &T,
    ) -> Ok {
        self.variant(index);
        value.serialize(self)
    }
    fn serialize_seq(self, len: Option<usize>) -> Result<Self, CodecError> {
        let len = len.ok_or_else(|| ser::Error::custom("sequence without a known length"))?;
        self.len(len);
        Ok(self)
    }
    fn serialize_tuple(self, _: usize) -> Result<Self, CodecError> {
        Ok(self)
    }
    fn serialize_tuple_struct(self, name: &'static str, _: usize) -> Result<Self, CodecError> {
        self.push_path(name);
        Ok(self)
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        index: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self, CodecError> {
        self.variant(index);
        Ok(self)
    }
    fn serialize_map(self, len: Option<usize>) -> Result<Self, CodecError> {
        let len = len.ok_or_else(|| ser::Error::custom("map without a known length"))?;
        self.len(len);
        Ok(self)
    }
    fn serialize_struct(self, name: &'static str, _: usize) -> Result<Self, CodecError> {
        self.push_path(name);
        Ok(self)
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        index: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self, CodecError> {
        self.variant(index);
        Ok(self)
    }
}

macro_rules! compound {
    ($trait:ident, $method:ident, $end_pops:literal) => {
        impl ser::$trait for &mut Encoder {
            type Ok = ();
            type Error = CodecError;
            fn $method<T: Serialize + ?Sized>(&mut self, value: &T) -> Ok {
                value.serialize(&mut **self)
            }
            fn end(self) -> Ok {
                if $end_pops {
                    self.pop_path();
                }
                Ok(())
            }
        }
    };
}
compound!(SerializeSeq, serialize_element, false);
compound!(SerializeTuple, serialize_element, false);
compound!(SerializeTupleStruct, serialize_field, true);
compound!(SerializeTupleVariant, serialize_field, false);

macro_rules! compound_fields {
    ($trait:ident, $end_pops:literal) => {
        impl ser::$trait for &mut Encoder {
            type Ok = ();
            type Error = CodecError;
            fn serialize_field<T: Serialize + ?Sized>(
                &mut self,
                key: &'static str,
                value: &T,
            ) -> Ok {
                self.push_path(key);
                let result = value.serialize(&mut **self);
                self.pop_path();
                result
            }
            fn end(self) -> Ok {
                if $end_pops {
                    self.pop_path();
                }
                Ok(())
            }
        }
    };
}
compound_fields!(SerializeStruct, true);
compound_fields!(SerializeStructVariant, false);

impl ser::SerializeMap for &mut Encoder {
    type Ok = ();
    type Error = CodecError;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> Ok {
        key.serialize(&mut **self)
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, value: &T) -> Ok {
        value.serialize(&mut **self)
    }
    fn end(self) -> Ok {
        Ok(())
    }
}

/// The reader half (a serde `Deserializer` over a byte slice).
pub struct Decoder<'de> {
    bytes: &'de [u8],
    pos: usize,
}

impl<'de> Decoder<'de> {
    /// An error at the current offset.
    pub fn err(&self, message: impl Into<String>) -> CodecError {
        CodecError {
            offset: self.pos,
            message: message.into(),
        }
    }

    /// The current offset into the bytes.
    pub fn offset(&self) -> usize {
        self.pos
    }

    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.bytes.len() - self.pos
    }

    /// A little-endian `u32`.
    pub fn u32(&mut self) -> Result<u32, CodecError> {
        Ok(u32::from_le_bytes(self.array()?))
    }

    /// A little-endian `u64`.
    pub fn u64(&mut self) -> Result<u64, CodecError> {
        Ok(u64::from_le_bytes(self.array()?))
    }

    /// A sequence length prefix, checked against the bytes that remain.
    pub fn seq_len(&mut self) -> Result<usize, CodecError> {
        self.len()
    }

    /// One serde value.
    pub fn value<T: serde::Deserialize<'de>>(&mut self) -> Result<T, CodecError> {
        T::deserialize(&mut *self).map_err(|e| self.locate(e))
    }

    /// Gives errors raised by visitors (offset unknown) the current offset.
    fn locate(&self, mut e: CodecError) -> CodecError {
        if e.offset == usize::MAX {
            e.offset = self.pos;
        }
        e
    }

    fn take(&mut self, n: usize) -> Result<&'de [u8], CodecError> {
        let remaining = self.bytes.len() - self.pos;
        if n > remaining {
            return Err(self.err(format!("need {n} bytes, {remaining} remain")));
        }
        let out = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Ok(out)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], CodecError> {
        let mut out = [0u8; N];
        out.copy_from_slice(self.take(N)?);
        Ok(out)
    }

    /// A length prefix, checked against the bytes that remain (every element of the
    /// formats stored here takes at least one byte).
    fn len(&mut self) -> Result<usize, CodecError> {
        let n = u64::from_le_bytes(self.array()?);
        let remaining = (self.bytes.len() - self.pos) as u64;
        if n > remaining {
            return Err(self.err(format!(
                "length {n} exceeds the {remaining} bytes that remain"
            )));
        }
        Ok(n as usize)
    }

    fn tag(&mut self) -> Result<bool, CodecError> {
        match self.array::<1>()?[0] {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(self.err(format!("invalid bool or option tag {b}"))),
        }
    }
}

macro_rules! de_num {
    ($($method:ident => $visit:ident, $t:ty;)*) => {$(
        fn $method<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, CodecError> {
            let v = <$t>::from_le_bytes(self.array()?);
            visitor.$visit(v)
        }
    )*};
}

impl<'de> de::Deserializer<'de> for &mut Decoder<'de> {
    type Error = CodecError;

    fn is_human_readable(&self) -> bool {
        false
    }

    fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, CodecError> {
        Err(self.err("the state format is not self-describing"))
    }

    fn deserialize_bool<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, CodecError> {
        let v = self.tag()?;
        visitor.visit_bool(v)
    }

    de_num! {
        deserialize_i8 => visit_i8, i8;
        deserialize_i16 => visit_i16, i16;
        deserialize_i32 => visit_i32, i32;
        deserialize_i64 => visit_i64, i64;
        deserialize_i128 => visit_i128, i128;
        deserialize_u8 => visit_u8, u8;
        deserialize_u16 => visit_u16, u16;
        deserialize_u32 => visit_u32, u32;
        deserialize_u64 => visit_u64, u64;
        deserialize_u128 => visit_u128, u128;
    }

    fn deserialize_f32<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, CodecError> {
        visitor.visit_f32(f32::from_bits(u32::from_le_bytes(self.array()?)))
    }
    fn deserialize_f64<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, CodecError> {
        visitor.visit_f64(f64::from_bits(u64::from_le_bytes(self.array()?)))
    }
    fn deserialize_char<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, CodecError> {
        let v = u32::from_le_bytes(self.array()?);
        let c = char::from_u32(v).ok_or_else(|| self.err(format!("invalid char {v:#x}")))?;
        visitor.visit_char(c)
    }
    fn deserialize_str<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, CodecError> {
        let n = self.len()?;
        let bytes = self.take(n)?;
        let s = std::str::from_utf8(bytes).map_err(|e| self.err(format!("bad UTF-8: {e}")))?;
        visitor.visit_borrowed_str(s)
    }
    fn deserialize_string<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, CodecError> {
        self.deserialize_str(visitor)
    }
    fn deserialize_bytes<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, CodecError> {
        let n = self.len()?;
        visitor.visit_borrowed_bytes(self.take(n)?)
    }
    fn deserialize_byte_buf<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, CodecError> {
        self.deserialize_bytes(visitor)
    }
    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, CodecError> {
        if self.tag()? {
            visitor.visit_some(self)
        } else {
            visitor.visit_none()
        }
    }
    fn deserialize_unit<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, CodecError> {
        visitor.visit_unit()
    }
    fn deserialize_unit_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        visitor: V,
    ) -> Result<V::Value, CodecError> {
        visitor.visit_unit()
    }
    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        visitor: V,
    ) -> Result<V::Value, CodecError> {
        visitor.visit_newtype_struct(self)
    }
    fn deserialize_seq<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, CodecError> {
        let n = self.len()?;
        visitor.visit_seq(Counted { d: self, left: n })
    }
    fn deserialize_tuple<V: Visitor<'de>>(
        self,
        len: usize,
        visitor: V,
    ) -> Result<V::Value, CodecError> {
        visitor.visit_seq(Counted { d: self, left: len })
    }
    fn deserialize_tuple_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        len: usize,
        visitor: V,
    ) -> Result<V::Value, CodecError> {
        visitor.visit_seq(Counted { d: self, left: len })
    }
    fn deserialize_map<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, CodecError> {
        let n = self.len()?;
        visitor.visit_map(Counted { d: self, left: n })
    }
    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, CodecError> {
        visitor.visit_seq(Counted {
            d: self,
            left: fields.len(),
        })
    }
    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _: &'static str,
        _: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, CodecError> {
        visitor.visit_enum(self)
    }
    fn deserialize_identifier<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, CodecError> {
        let v = u32::from_le_bytes(self.array()?);
        visitor.visit_u32(v)
    }
    fn deserialize_ignored_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, CodecError> {
        Err(self.err("the state format cannot skip unknown data"))
    }
}

struct Counted<'a, 'de> {
    d: &'a mut Decoder<'de>,
    left: usize,
}

impl<'de> de::SeqAccess<'de> for Counted<'_, 'de> {
    type Error = CodecError;
    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, CodecError> {
        if self.left == 0 {
            return Ok(None);
        }
        self.left -= 1;
        seed.deserialize(&mut *self.d).map(Some)
    }
    fn size_hint(&self) -> Option<usize> {
        // Capped: a hint is used to pre-allocate, and lengths are already checked against
        // the remaining bytes, but a tuple length comes from the caller.
        Some(self.left.min(4096))
    }
}

impl<'de> de::MapAccess<'de> for Counted<'_, 'de> {
    type Error = CodecError;
    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, CodecError> {
        if self.left == 0 {
            return Ok(None);
        }
        self.left -= 1;
        seed.deserialize(&mut *self.d).map(Some)
    }
    fn next_value_seed<V: DeserializeSeed<'de>>(
        &mut self,
        seed: V,
    ) -> Result<V::Value, CodecError> {
        seed.deserialize(&mut *self.d)
    }
    fn size_hint(&self) -> Option<usize> {
        Some(self.left.min(4096))
    }
}

impl<'de> de::EnumAccess<'de> for &mut Decoder<'de> {
    type Error = CodecError;
    type Variant = Self;
    fn variant_seed<V: DeserializeSeed<'de>>(
        self,
        seed: V,
    ) -> Result<(V::Value, Self), CodecError> {
        let index = u32::from_le_bytes(self.array()?);
        let de: de::value::U32Deserializer<CodecError> = index.into_deserializer();
        let value = seed.deserialize(de).map_err(|e| self.locate(e))?;
        Ok((value, self))
    }
}

impl<'de> de::VariantAccess<'de> for &mut Decoder<'de> {
    type Error = CodecError;
    fn unit_variant(self) -> Result<(), CodecError> {
        Ok(())
    }
    fn newtype_variant_seed<T: DeserializeSeed<'de>>(
        self,
        seed: T,
    ) -> Result<T::Value, CodecError> {
        seed.deserialize(self)
    }
    fn tuple_variant<V: Visitor<'de>>(
        self,
        len: usize,
        visitor: V,
    ) -> Result<V::Value, CodecError> {
        visitor.visit_seq(Counted { d: self, left: len })
    }
    fn struct_variant<V: Visitor<'de>>(
        self,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, CodecError> {
        visitor.visit_seq(Counted {
            d: self,
            left: fields.len(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
    enum Kind {
        A,
        B(u8),
        C { x: f64, y: Option<i32> },
    }

    #[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
    struct Sample {
        n: u64,
        name: String,
        v: Vec<[f64; 3]>,
        kinds: Vec<Kind>,
        pair: (bool, char),
        map: std::collections::BTreeMap<u32, String>,
    }

    fn sample() -> Sample {
        Sample {
            n: u64::MAX - 3,
            name: "héllo".into(),
            v: vec![[1.0, -0.0, f64::MIN_POSITIVE], [f64::INFINITY, 2.5, 1e300]],
            kinds: vec![
                Kind::A,
                Kind::B(7),
                Kind::C {
                    x: 0.1,
                    y: Some(-4),
                },
            ],
            pair: (true, 'ß'),
            map: [(3, "three".to_string()), (9, String::new())].into(),
        }
    }

    #[test]
    fn round_trips_bit_exactly() {
        let s = sample();
        let bytes = to_bytes(&s).unwrap();
        let back: Sample = from_bytes(&bytes).unwrap();
        assert_eq!(back, s);
        assert_eq!(back.v[0][1].to_bits(), (-0.0f64).to_bits());
        assert_eq!(to_bytes(&back).unwrap(), bytes);
    }

    #[test]
    fn every_truncation_is_an_error_with_an_offset() {
        let bytes = to_bytes(&sample()).unwrap();
        for cut in 0..bytes.len() {
            let err = from_bytes::<Sample>(&bytes[..cut]).unwrap_err();
            assert!(err.offset <= cut, "offset {} past cut {cut}", err.offset);
        }
        let mut longer = bytes.clone();
        longer.push(0);
        let err = from_bytes::<Sample>(&longer).unwrap_err();
        assert_eq!(err.offset, bytes.len());
    }

    #[test]
    fn huge_lengths_are_rejected_before_allocating() {
        let mut bytes = to_bytes(&Vec::<u64>::new()).unwrap();
        bytes[..8].copy_from_slice(&u64::MAX.to_le_bytes());
        let err = from_bytes::<Vec<u64>>(&bytes).unwrap_err();
        assert_eq!(err.offset, 8);
        assert!(err.message.contains("exceeds"), "{}", err.message);
    }
}
