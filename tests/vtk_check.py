#!/usr/bin/env python3
"""Reads a tsolid bezier.vtu with VTK's own XML reader and checks it against tsolid.

usage: python3 tests/vtk_check.py FILE.vtu SAMPLES.json

SAMPLES.json: {"size": <model size>, "tolerance": <relative>, "cells": [{"degrees": [p0,p1,p2],
"samples": [[r,s,t], ...], "expected": [[x,y,z], ...]}, ...]} with tsolid's own evaluation.

Checks: the point array RationalWeights and the cell array HigherOrderDegrees are designated as
such (not merely named), every cell has type 79 (VTK_BEZIER_HEXAHEDRON) and the expected degrees,
every weight is > 0, and VTK's evaluation of each cell (vtkGenericCell.EvaluateLocation, which
applies the rational weights and degrees) equals tsolid's within tolerance * size.
Exit codes: 0 ok, 1 check failed, 3 the vtk package is missing.
"""
import json
import sys

try:
    import vtk
except ImportError:
    print("vtk_check: the 'vtk' Python package is not installed (pip install vtk)", file=sys.stderr)
    sys.exit(3)

VTK_BEZIER_HEXAHEDRON = 79


def fail(msg):
    print("vtk_check: FAIL: " + msg, file=sys.stderr)
    sys.exit(1)


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    path, samples_path = sys.argv[1], sys.argv[2]
    with open(samples_path) as f:
        samples = json.load(f)

    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(path)
    reader.Update()
    grid = reader.GetOutput()
    n_cells = grid.GetNumberOfCells()
    if n_cells != len(samples["cells"]):
        fail(f"{n_cells} cells in the file, {len(samples['cells'])} in the samples")

    weights = grid.GetPointData().GetRationalWeights()
    if weights is None or weights.GetName() != "RationalWeights":
        fail("point data has no array designated RationalWeights")
    degrees = grid.GetCellData().GetHigherOrderDegrees()
    if degrees is None or degrees.GetName() != "HigherOrderDegrees":
        fail("cell data has no array designated HigherOrderDegrees")
    if degrees.GetNumberOfComponents() != 3:
        fail("HigherOrderDegrees does not have 3 components")
    w_min = min(weights.GetValue(i) for i in range(weights.GetNumberOfTuples()))
    if not w_min > 0.0:
        fail(f"a rational weight is not positive: {w_min}")

    tol = samples["tolerance"] * samples["size"]
    cell = vtk.vtkGenericCell()
    worst = 0.0
    n_points = 0
    for c, expected in enumerate(samples["cells"]):
        if grid.GetCellType(c) != VTK_BEZIER_HEXAHEDRON:
            fail(f"cell {c} has type {grid.GetCellType(c)}")
        got_degrees = [int(round(v)) for v in degrees.GetTuple3(c)]
        if got_degrees != expected["degrees"]:
            fail(f"cell {c}: degrees {got_degrees}, expected {expected['degrees']}")
        grid.GetCell(c, cell)
        if cell.GetCellType() != VTK_BEZIER_HEXAHEDRON:
            fail(f"cell {c}: generic cell type {cell.GetCellType()}")
        n = cell.GetNumberOfPoints()
        want_n = (got_degrees[0] + 1) * (got_degrees[1] + 1) * (got_degrees[2] + 1)
        if n != want_n:
            fail(f"cell {c}: {n} points, expected {want_n}")
        for pc, x_ref in zip(expected["samples"], expected["expected"]):
            x = [0.0, 0.0, 0.0]
            w = [0.0] * n
            sub_id = vtk.reference(0)
            cell.EvaluateLocation(sub_id, pc, x, w)
            err = max(abs(a - b) for a, b in zip(x, x_ref))
            worst = max(worst, err)
            n_points += 1
            if not err <= tol:
                fail(f"cell {c} at {pc}: VTK {x}, tsolid {x_ref}, error {err} > {tol}")
    print(
        f"vtk_check: ok: VTK {vtk.vtkVersion.GetVTKVersion()}, {n_cells} cells, "
        f"{n_points} points, max error {worst:.3e} (tolerance {tol:.3e}), min weight {w_min:.6g}"
    )


if __name__ == "__main__":
    main()
