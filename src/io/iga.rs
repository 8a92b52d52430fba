//! The Bézier extraction file `tspline.iga`, `volume` variant of the Rhino T-spline plug-in
//! layout read by tIGAr and GeoPDEs (docs/formats.md §2), and a parser for it.
//!
//! ```text
//! type volume
//! nodeN <n>
//! elemN <m>
//! node <x> <y> <z> <w>            (n lines)
//! belem <n_e> 3 3 3               (per element)
//! <n_e global node ids, 0-based>
//! <n_e rows of 64 coefficients, ξ fastest>
//! set <count> node|elem <name> <ids…>   (optional)
//! ```
//! Numbers are written in the shorter of Rust's two shortest round-trip forms, plain (`{}`,
//! e.g. `0.25`, `0`, `1`) or scientific (`{:e}`, e.g. `1.52587890625e-5`), so parsing the file
//! back reproduces every f64 bit for bit. The format has dense operator rows (formats.md §2),
//! so an element lists only the functions that do not vanish on it, and the many zero
//! coefficients are one character each.

use std::fmt::Write as _;

use glam::DVec3;

/// One Bézier element of the file.
#[derive(Debug, Clone, PartialEq)]
pub struct IgaElement {
    /// Degrees (3,3,3 for the T-spline; kept for the `belem` line).
    pub degrees: [usize; 3],
    /// Global node ids of the n_e active functions.
    pub nodes: Vec<usize>,
    /// Extraction operator, row-major n_e × (p0+1)(p1+1)(p2+1).
    pub operator: Vec<f64>,
}

/// Whether a named set lists nodes or elements.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SetKind {
    /// Node ids.
    Node,
    /// Element ids.
    Elem,
}

/// A named set of node or element ids.
#[derive(Debug, Clone, PartialEq)]
pub struct IgaSet {
    /// Node or element set.
    pub kind: SetKind,
    /// Name (one whitespace-free token).
    pub name: String,
    /// The ids.
    pub ids: Vec<usize>,
}

/// The contents of a `volume` `.iga` file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct IgaVolume {
    /// Cartesian control points.
    pub nodes: Vec<DVec3>,
    /// Control weights (one per node).
    pub weights: Vec<f64>,
    /// Bézier elements.
    pub elements: Vec<IgaElement>,
    /// Optional named sets.
    pub sets: Vec<IgaSet>,
}

/// Why a `.iga` file could not be parsed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IgaError {
    /// The file ended early.
    #[error("file ends at line {line} while reading {expected}")]
    UnexpectedEnd {
        /// Last line read.
        line: usize,
        /// What was expected.
        expected: &'static str,
    },
    /// A keyword was missing.
    #[error("line {line}: expected keyword {expected}")]
    Keyword {
        /// Line (1-based).
        line: usize,
        /// The keyword.
        expected: &'static str,
    },
    /// The type is not `volume`.
    #[error("line {line}: only type volume is supported")]
    NotVolume {
        /// Line (1-based).
        line: usize,
    },
    /// A number did not parse.
    #[error("line {line}, token {token}: not a valid {expected}")]
    BadNumber {
        /// Line (1-based).
        line: usize,
        /// Token index on the line (0-based).
        token: usize,
        /// What was expected.
        expected: &'static str,
    },
    /// A node id is out of range.
    #[error("element {element}: node id {id} out of range (nodeN {n_nodes})")]
    NodeId {
        /// Element.
        element: usize,
        /// The id.
        id: usize,
        /// Number of nodes.
        n_nodes: usize,
    },
    /// Unexpected content after the elements.
    #[error("line {line}: unexpected content after the elements")]
    Trailing {
        /// Line (1-based).
        line: usize,
    },
}

/// Node ids of an element as [`write_iga_to`] reads them: an [`IgaElement`]'s, or the `u32`
/// function ids of a Bézier operator.
#[derive(Debug, Clone, Copy)]
pub enum IgaIds<'a> {
    /// `usize` ids.
    Wide(&'a [usize]),
    /// `u32` ids.
    Narrow(&'a [u32]),
}

impl IgaIds<'_> {
    fn len(&self) -> usize {
        match self {
            IgaIds::Wide(ids) => ids.len(),
            IgaIds::Narrow(ids) => ids.len(),
        }
    }

    /// The ids as one line.
    fn push_line(&self, s: &mut Text) {
        match self {
            IgaIds::Wide(ids) => write_tokens(s, ids.iter()),
            IgaIds::Narrow(ids) => write_tokens(s, ids.iter()),
        }
    }
}

/// One element as [`write_iga_to`] reads it (borrowed, so a writer of a large model copies
/// no operator).
#[derive(Debug, Clone, Copy)]
pub struct IgaElementRef<'a> {
    /// Degrees (3,3,3 for the T-spline).
    pub degrees: [usize; 3],
    /// Global node ids of the active functions.
    pub nodes: IgaIds<'a>,
    /// Extraction operator, row-major (one row per node id).
    pub operator: &'a [f64],
}

impl<'a> From<&'a IgaElement> for IgaElementRef<'a> {
    fn from(e: &'a IgaElement) -> Self {
        IgaElementRef {
            degrees: e.degrees,
            nodes: IgaIds::Wide(&e.nodes),
            operator: &e.operator,
        }
    }
}

/// The text is handed to the writer in pieces of about this many bytes.
const CHUNK: usize = 1 << 16;

/// Writes the file contents. The header comment notes the zero-boundary-weight convention.
pub fn write_iga(volume: &IgaVolume) -> String {
    let mut bytes = Vec::new();
    // Writing into a `Vec` cannot fail.
    let _ = write_iga_to(
        &mut bytes,
        &volume.nodes,
        &volume.weights,
        volume.elements.iter().map(IgaElementRef::from),
        &volume.sets,
    );
    // The writer emits ASCII only.
    String::from_utf8(bytes).unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned())
}

/// Streams the file of `nodes` (with `weights`), `elements` and `sets` to `out` in pieces of
/// about 64 KiB (the elements: in windows of [`WINDOW_ELEMENTS`], formatted in parallel on
/// the current thread pool): the bytes of [`write_iga`] without the whole text in memory (the
/// bunny's file is 4.5 GB). `elements` is counted for the `elemN` line.
pub fn write_iga_to<'a, W: std::io::Write + ?Sized>(
    out: &mut W,
    nodes: &[DVec3],
    weights: &[f64],
    elements: impl ExactSizeIterator<Item = IgaElementRef<'a>>,
    sets: &[IgaSet],
) -> std::io::Result<()> {
    let mut s = Text::with_capacity(2 * CHUNK);
    s.push_str("# tsolid solid T-spline, Bezier extraction (volume variant of the Rhino T-spline .iga layout)\n");
    s.push_str("# rows: one per active T-spline function, columns: Bernstein index, xi fastest (Zhang-Wang-Hughes Eq. 9)\n");
    s.push_str("# boundary convention: every T-spline function vanishes on the boundary (zero knot intervals),\n");
    s.push_str("# so Bezier weights of boundary faces are 0 and the rational map is a removable 0/0 there;\n");
    s.push_str("# quadrature points are interior, but boundary integrals must first cancel the common (1-s) or s\n");
    s.push_str("# factor of numerator and weight (q_k = 3 p_k/(3-k), resp. q_{k-1} = 3 p_k/k)\n");
    s.push_str("type volume\n");
    let _ = writeln!(s, "nodeN {}", nodes.len());
    let _ = writeln!(s, "elemN {}", elements.len());
    fn spill<W: std::io::Write + ?Sized>(
        out: &mut W,
        s: &mut Text,
        at: usize,
    ) -> std::io::Result<()> {
        if s.0.len() >= at {
            out.write_all(&s.0)?;
            s.0.clear();
        }
        Ok(())
    }
    for (p, w) in nodes.iter().zip(weights) {
        s.push_str("node");
        for v in [p.x, p.y, p.z, *w] {
            s.push(b' ');
            push_f64(&mut s, v);
        }
        s.push(b'\n');
        spill(out, &mut s, CHUNK)?;
    }
    // The elements are formatted in parallel, a window at a time, in batches written in
    // order: the same bytes as one after the other, with at most a window's text in memory.
    spill(out, &mut s, 0)?;
    let elements: Vec<IgaElementRef<'a>> = elements.collect();
    for window in elements.chunks(WINDOW_ELEMENTS) {
        let batches: Vec<&[IgaElementRef<'a>]> = window.chunks(BATCH_ELEMENTS).collect();
        let texts = crate::par::map(&batches, |batch| {
            let mut t = Text::default();
            for e in *batch {
                push_element(&mut t, e);
            }
            t
        });
        for t in texts {
            out.write_all(&t.0)?;
        }
    }
    for set in sets {
        let kind = match set.kind {
            SetKind::Node => "node",
            SetKind::Elem => "elem",
        };
        let _ = write!(s, "set {} {kind} {}", set.ids.len(), set.name);
        for id in &set.ids {
            let _ = write!(s, " {id}");
        }
        s.push(b'\n');
        spill(out, &mut s, CHUNK)?;
    }
    spill(out, &mut s, 0)?;
    out.flush()
}

/// Elements per formatting task of [`write_iga_to`].
const BATCH_ELEMENTS: usize = 16;

/// Elements formatted before their text is written (the bunny's 102,678 elements average
/// 44 KB of text each, so a window is about 45 MB).
const WINDOW_ELEMENTS: usize = 1024;

/// One element's `belem` line, node-id line and operator rows.
fn push_element(s: &mut Text, e: &IgaElementRef<'_>) {
    let [p0, p1, p2] = e.degrees;
    let _ = writeln!(s, "belem {} {p0} {p1} {p2}", e.nodes.len());
    e.nodes.push_line(s);
    let width = (p0 + 1) * (p1 + 1) * (p2 + 1);
    for row in e.operator.chunks(width.max(1)) {
        let mut first = true;
        for v in row {
            if !first {
                s.push(b' ');
            }
            first = false;
            push_f64(s, *v);
        }
        s.push(b'\n');
    }
}

/// Appends the shorter of the plain (`{}`) and the scientific (`{:e}`) shortest round-trip
/// form of `v`; the plain one when it has at most 6 characters or is not longer. Both forms
/// have the same shortest digits, so `v` is formatted once and the form is laid out from its
/// digits and exponent (the same bytes `{}` or `{:e}` write). The digits come from `zmij` (a
/// Schubfach formatter: the standard library's shortest digits, faster), or from the
/// standard library's `{:e}` where an exact tie between two shortest candidates is possible
/// ([`tie_possible`]: zmij rounds such a tie to even, the standard library up).
fn push_f64(s: &mut Text, v: f64) {
    if v == 0.0 {
        s.push_str(if v.is_sign_negative() { "-0" } else { "0" });
        return;
    }
    if !v.is_finite() {
        let _ = write!(s, "{v}");
        return;
    }
    let mut zb = zmij::Buffer::new();
    let mut std_text = StdText {
        bytes: [0; 32],
        len: 0,
    };
    let text = if tie_possible(v) {
        // zmij breaks a tie between two shortest candidates to even, the standard library
        // upwards: these few numbers take the standard library's digits.
        if write!(std_text, "{v:e}").is_err() {
            let _ = write!(s, "{v}");
            return;
        }
        &std_text.bytes[..std_text.len]
    } else {
        zb.format_finite(v).as_bytes()
    };
    let negative = text.first() == Some(&b'-');
    let body = &text[usize::from(negative)..];
    let (mantissa, e10) = match body.iter().position(|&b| b == b'e' || b == b'E') {
        Some(p) => (&body[..p], parse_exponent(&body[p + 1..])),
        None => (body, 0),
    };
    // The significant digits (no leading or trailing zeros) and the decimal exponent of the
    // first one.
    let mut digits = [0u8; 32];
    let mut n = 0usize;
    let mut int_len = mantissa
        .iter()
        .position(|&b| b == b'.')
        .unwrap_or(mantissa.len()) as i64;
    for &b in mantissa {
        if b == b'.' {
            continue;
        }
        if n == 0 && b == b'0' {
            int_len -= 1;
        } else if n < digits.len() {
            digits[n] = b;
            n += 1;
        }
    }
    while n > 0 && digits[n - 1] == b'0' {
        n -= 1;
    }
    if n == 0 {
        let _ = write!(s, "{v}");
        return;
    }
    let digits = &digits[..n];
    let exp = int_len - 1 + e10;
    let n = n as i64;
    let sign = i64::from(negative);
    let plain_len = sign
        + if exp >= n - 1 {
            exp + 1
        } else if exp >= 0 {
            n + 1
        } else {
            n + 1 - exp
        };
    let exp_abs = exp.unsigned_abs();
    let exp_digits = match exp_abs {
        0..=9 => 1,
        10..=99 => 2,
        _ => 3,
    };
    let sci_len = sign + n + i64::from(n > 1) + 1 + i64::from(exp < 0) + exp_digits;
    let out = &mut s.0;
    if negative {
        out.push(b'-');
    }
    if plain_len > 6 && sci_len < plain_len {
        out.push(digits[0]);
        if n > 1 {
            out.push(b'.');
            out.extend_from_slice(&digits[1..]);
        }
        out.push(b'e');
        if exp < 0 {
            out.push(b'-');
        }
        if exp_abs >= 100 {
            out.push(b'0' + (exp_abs / 100) as u8);
        }
        if exp_abs >= 10 {
            out.push(b'0' + (exp_abs / 10 % 10) as u8);
        }
        out.push(b'0' + (exp_abs % 10) as u8);
    } else if exp >= n - 1 {
        out.extend_from_slice(digits);
        out.extend(std::iter::repeat_n(b'0', (exp - (n - 1)) as usize));
    } else if exp >= 0 {
        let point = (exp + 1) as usize;
        out.extend_from_slice(&digits[..point]);
        out.push(b'.');
        out.extend_from_slice(&digits[point..]);
    } else {
        out.extend_from_slice(b"0.");
        out.extend(std::iter::repeat_n(b'0', (-exp - 1) as usize));
        out.extend_from_slice(digits);
    }
}

/// The writer's text: ASCII bytes (numbers are laid out byte by byte, with no UTF-8 checks).
#[derive(Debug, Default)]
struct Text(Vec<u8>);

impl Text {
    fn with_capacity(n: usize) -> Self {
        Text(Vec::with_capacity(n))
    }

    fn push_str(&mut self, s: &str) {
        self.0.extend_from_slice(s.as_bytes());
    }

    fn push(&mut self, b: u8) {
        self.0.push(b);
    }
}

impl std::fmt::Write for Text {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        self.push_str(s);
        Ok(())
    }
}

/// Whether `v` (finite, non-zero) can lie exactly halfway between two shortest decimal
/// candidates. Such a midpoint `(10 D + 5) · 10^k` has at most 18 significant digits (`D` has
/// at most 17), and an integer `v` is never one (its rounding interval is narrower than the
/// candidates' spacing at its last digit); a `v = m · 2^−j` with `m` odd has the `m · 5^j` of
/// its exact decimal expansion as significant digits, so it can be one only when that is
/// below 2^61 (≥ 19 digits above). Typical operator entries (j ≈ 50) are far above; short
/// dyadic ones (0.25, 1.375) are below and take the standard library's path.
fn tie_possible(v: f64) -> bool {
    let bits = v.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i64;
    let fraction = bits & ((1u64 << 52) - 1);
    let (m, e2) = if biased == 0 {
        (fraction, -1074)
    } else {
        (fraction | (1u64 << 52), biased - 1075)
    };
    if m == 0 {
        return false;
    }
    let t = i64::from(m.trailing_zeros());
    let j = -(e2 + t);
    if j <= 0 {
        return false;
    }
    let odd_bits = i64::from(64 - (m >> t).leading_zeros());
    // log2(m · 5^j) ≥ (bits of m) − 1 + j log2(5); a margin of one bit.
    (odd_bits - 1) as f64 + 2.321_928_094_887_362 * j as f64 <= 62.0
}

/// A stack buffer for the standard library's `{:e}` of one number (at most 24 bytes).
struct StdText {
    bytes: [u8; 32],
    len: usize,
}

impl std::fmt::Write for StdText {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        let end = self.len + s.len();
        let slot = self.bytes.get_mut(self.len..end).ok_or(std::fmt::Error)?;
        slot.copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

/// The decimal exponent after a formatter's `e` (an optional sign, then digits).
fn parse_exponent(b: &[u8]) -> i64 {
    let (negative, digits) = match b.first() {
        Some(b'-') => (true, &b[1..]),
        Some(b'+') => (false, &b[1..]),
        _ => (false, b),
    };
    let e = digits
        .iter()
        .take_while(|d| d.is_ascii_digit())
        .fold(0i64, |e, d| 10 * e + i64::from(d - b'0'));
    if negative {
        -e
    } else {
        e
    }
}

fn write_tokens<T: std::fmt::Display>(s: &mut Text, items: impl Iterator<Item = T>) {
    let mut first = true;
    for v in items {
        if !first {
            s.push(b' ');
        }
        first = false;
        let _ = write!(s, "{v}");
    }
    s.push(b'\n');
}

/// Token stream over non-comment lines, with 1-based line numbers and token indices.
struct Tokens<'a> {
    items: Vec<(usize, usize, &'a str)>,
    pos: usize,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str) -> Self {
        let mut items = Vec::new();
        for (l, line) in text.lines().enumerate() {
            if line.trim_start().starts_with('#') {
                continue;
            }
            for (t, tok) in line.split_whitespace().enumerate() {
                items.push((l + 1, t, tok));
            }
        }
        Tokens { items, pos: 0 }
    }

    fn line(&self) -> usize {
        self.items
            .get(self.pos.min(self.items.len().saturating_sub(1)))
            .map_or(0, |t| t.0)
    }

    fn next(&mut self, expected: &'static str) -> Result<(usize, usize, &'a str), IgaError> {
        let item = self
            .items
            .get(self.pos)
            .copied()
            .ok_or(IgaError::UnexpectedEnd {
                line: self.line(),
                expected,
            })?;
        self.pos += 1;
        Ok(item)
    }

    fn keyword(&mut self, kw: &'static str) -> Result<(), IgaError> {
        let (line, _, tok) = self.next(kw)?;
        if tok == kw {
            Ok(())
        } else {
            Err(IgaError::Keyword { line, expected: kw })
        }
    }

    fn usize(&mut self, expected: &'static str) -> Result<usize, IgaError> {
        let (line, token, tok) = self.next(expected)?;
        tok.parse().map_err(|_| IgaError::BadNumber {
            line,
            token,
            expected,
        })
    }

    fn f64(&mut self, expected: &'static str) -> Result<f64, IgaError> {
        let (line, token, tok) = self.next(expected)?;
        tok.parse().map_err(|_| IgaError::BadNumber {
            line,
            token,
            expected,
        })
    }
}

/// Parses a `volume` `.iga` file.
pub fn parse_iga(text: &str) -> Result<IgaVolume, IgaError> {
    let mut t = Tokens::new(text);
    t.keyword("type")?;
    let (line, _, ty) = t.next("volume")?;
    if ty != "volume" {
        return Err(IgaError::NotVolume { line });
    }
    t.keyword("nodeN")?;
    let n_nodes = t.usize("node count")?;
    t.keyword("elemN")?;
    let n_elements = t.usize("element count")?;
    let mut volume = IgaVolume {
        nodes: Vec::with_capacity(n_nodes),
        weights: Vec::with_capacity(n_nodes),
        ..IgaVolume::default()
    };
    for _ in 0..n_nodes {
        t.keyword("node")?;
        let p = DVec3::new(t.f64("x")?, t.f64("y")?, t.f64("z")?);
        volume.nodes.push(p);
        volume.weights.push(t.f64("weight")?);
    }
    for element in 0..n_elements {
        t.keyword("belem")?;
        let n_e = t.usize("active function count")?;
        let degrees = [t.usize("degree")?, t.usize("degree")?, t.usize("degree")?];
        let mut nodes = Vec::with_capacity(n_e);
        for _ in 0..n_e {
            let id = t.usize("node id")?;
            if id >= n_nodes {
                return Err(IgaError::NodeId {
                    element,
                    id,
                    n_nodes,
                });
            }
            nodes.push(id);
        }
        let width = (degrees[0] + 1) * (degrees[1] + 1) * (degrees[2] + 1);
        let mut operator = Vec::with_capacity(n_e * width);
        for _ in 0..n_e * width {
            operator.push(t.f64("coefficient")?);
        }
        volume.elements.push(IgaElement {
            degrees,
            nodes,
            operator,
        });
    }
    while t.pos < t.items.len() {
        let (line, _, tok) = t.next("set")?;
        if tok != "set" {
            return Err(IgaError::Trailing { line });
        }
        let count = t.usize("set size")?;
        let (line, _, kind) = t.next("set kind")?;
        let kind = match kind {
            "node" => SetKind::Node,
            "elem" => SetKind::Elem,
            _ => {
                return Err(IgaError::Keyword {
                    line,
                    expected: "node or elem",
                })
            }
        };
        let (_, _, name) = t.next("set name")?;
        let mut ids = Vec::with_capacity(count);
        for _ in 0..count {
            ids.push(t.usize("set id")?);
        }
        volume.sets.push(IgaSet {
            kind,
            name: name.to_string(),
            ids,
        });
    }
    Ok(volume)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The writer's number layout, into a `String`.
    fn push_f64(s: &mut String, v: f64) {
        let mut t = Text::default();
        super::push_f64(&mut t, v);
        s.push_str(std::str::from_utf8(&t.0).expect("ASCII"));
    }

    proptest::proptest! {
        /// Every finite f64 reads back bit for bit, never longer than `{:e}`.
        #[test]
        fn numbers_round_trip_in_the_shorter_form(bits in proptest::prelude::any::<u64>()) {
            let v = f64::from_bits(bits);
            proptest::prop_assume!(v.is_finite());
            let mut s = String::new();
            push_f64(&mut s, v);
            let back: f64 = s.parse().expect("a number");
            proptest::prop_assert_eq!(back.to_bits(), v.to_bits());
            let sci = format!("{v:e}");
            proptest::prop_assert!(s.len() <= sci.len(), "{} longer than {}", s, sci);
        }
    }

    /// The former two-pass writer: `{}`, then `{:e}` when that is shorter and `{}` is over 6.
    fn push_f64_two_pass(s: &mut String, v: f64) {
        if v == 0.0 {
            s.push_str(if v.is_sign_negative() { "-0" } else { "0" });
            return;
        }
        let plain = format!("{v}");
        let sci = format!("{v:e}");
        s.push_str(if plain.len() > 6 && sci.len() < plain.len() {
            &sci
        } else {
            &plain
        });
    }

    proptest::proptest! {
        /// The one-pass writer writes the two-pass writer's bytes: for any bits, for round
        /// decimals of every magnitude (the plain/scientific boundary cases), and for short
        /// dyadic numbers near 2^53 (where two shortest candidates can tie).
        #[test]
        fn one_pass_writes_the_two_pass_bytes(
            bits in proptest::prelude::any::<u64>(),
            mantissa in 1u64..100_000_000,
            exp in -330i32..310,
            dyadic in (1u64 << 40)..(1u64 << 53),
            shift in 1i32..8,
        ) {
            let tie_prone = dyadic as f64 * 2f64.powi(-shift);
            for v in [f64::from_bits(bits), mantissa as f64 * 10f64.powi(exp), -(mantissa as f64) * 10f64.powi(exp), tie_prone, -tie_prone] {
                if !v.is_finite() {
                    continue;
                }
                let (mut a, mut b) = (String::new(), String::new());
                push_f64(&mut a, v);
                push_f64_two_pass(&mut b, v);
                proptest::prop_assert_eq!(a, b);
            }
        }
    }

    /// A writer that records the size of every write.
    struct Pieces(Vec<u8>, Vec<usize>);

    impl std::io::Write for Pieces {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0.extend_from_slice(buf);
            self.1.push(buf.len());
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn the_stream_is_the_text_in_bounded_pieces() {
        // 300 elements of 8 functions: about 0.6 MB of text, so many pieces.
        let volume = IgaVolume {
            nodes: (0..400)
                .map(|i| DVec3::new(i as f64 / 3.0, -0.1 * i as f64, 1e-7))
                .collect(),
            weights: vec![1.0; 400],
            elements: (0..300)
                .map(|e| IgaElement {
                    degrees: [3, 3, 3],
                    nodes: (e..e + 8).collect(),
                    operator: (0..8 * 64).map(|k| (k * e) as f64 / 7.0).collect(),
                })
                .collect(),
            sets: vec![IgaSet {
                kind: SetKind::Node,
                name: "x".into(),
                ids: vec![1, 2],
            }],
        };
        let text = write_iga(&volume);
        let mut out = Pieces(Vec::new(), Vec::new());
        let narrow: Vec<Vec<u32>> = volume
            .elements
            .iter()
            .map(|e| e.nodes.iter().map(|&n| n as u32).collect())
            .collect();
        let elements = volume
            .elements
            .iter()
            .zip(&narrow)
            .map(|(e, ids)| IgaElementRef {
                degrees: e.degrees,
                nodes: IgaIds::Narrow(ids),
                operator: &e.operator,
            });
        write_iga_to(
            &mut out,
            &volume.nodes,
            &volume.weights,
            elements,
            &volume.sets,
        )
        .expect("writes");
        assert_eq!(out.0, text.as_bytes(), "u32 ids write the same text");
        assert!(out.1.len() > 5, "{} pieces", out.1.len());
        // A piece is at most one chunk plus one element's text, or one batch of elements.
        assert!(
            out.1
                .iter()
                .all(|&n| n < CHUNK.max(BATCH_ELEMENTS * (8 * 64 * 24 + 200))),
            "{:?}",
            out.1
        );
        assert_eq!(parse_iga(&text).expect("parses"), volume);
    }

    /// Every boundary between the two forms: short mantissas at every exponent near 0.
    #[test]
    fn one_pass_writes_the_two_pass_bytes_at_the_form_boundaries() {
        // A tie between two shortest candidates (…061.2 and …061.3): the standard library
        // rounds it up.
        let tie = f64::from_bits(14_059_200_038_474_303_765); // −1992300269589061.25
        assert!(tie_possible(tie) && !tie_possible(1.0 / 3.0) && !tie_possible(12345.0));
        let mut a = String::new();
        push_f64(&mut a, tie);
        assert_eq!(a, "-1992300269589061.3");
        for m in [1.0, 2.5, 12.0, 123.0, 1234.0, 12345.0, 123456.0, 1.5, 0.75] {
            for e in -12..=12 {
                for v in [m * 10f64.powi(e), -m * 10f64.powi(e)] {
                    let (mut a, mut b) = (String::new(), String::new());
                    push_f64(&mut a, v);
                    push_f64_two_pass(&mut b, v);
                    assert_eq!(a, b, "{v:e}");
                }
            }
        }
    }

    #[test]
    fn typical_coefficients_are_short() {
        let mut s = String::new();
        for v in [0.0, 1.0, 0.25, 0.125, 1.0 / 3.0, 1.52587890625e-5, -0.0] {
            push_f64(&mut s, v);
            s.push(' ');
        }
        assert_eq!(s, "0 1 0.25 0.125 0.3333333333333333 1.52587890625e-5 -0 ");
    }

    #[test]
    fn errors_name_the_line() {
        assert_eq!(
            parse_iga("type surface\n"),
            Err(IgaError::NotVolume { line: 1 })
        );
        assert_eq!(
            parse_iga("# c\ntype volume\nnodeN x\n"),
            Err(IgaError::BadNumber {
                line: 3,
                token: 1,
                expected: "node count"
            })
        );
        let text = "type volume\nnodeN 1\nelemN 1\nnode 0 0 0 1\nbelem 1 0 0 0\n5\n1\n";
        assert_eq!(
            parse_iga(text),
            Err(IgaError::NodeId {
                element: 0,
                id: 5,
                n_nodes: 1
            })
        );
    }
}
