"""What VTK reads from the pipeline's outputs, as one JSON object on stdout (for tests/tools.rs).

    python vtk_read.py FRAMES.xdmf MESH.ply [MESH.ply ...]

The XDMF time series is read with vtkXdmfReader, ParaView's "XDMF Reader", headless; each
PLY mesh with vtkPLYReader. Every value is written out in full, so that the test compares
them with what the pipeline wrote, not with a summary.
"""

import json
import sys

from vtkmodules.vtkCommonCore import vtkIdList
from vtkmodules.vtkCommonExecutionModel import vtkStreamingDemandDrivenPipeline
from vtkmodules.vtkIOPLY import vtkPLYReader
from vtkmodules.vtkIOXdmf2 import vtkXdmfReader


def values(array):
    """The tuples of a vtkDataArray, flattened."""
    n, c = array.GetNumberOfTuples(), array.GetNumberOfComponents()
    return [array.GetComponent(i, j) for i in range(n) for j in range(c)]


def read_xdmf(path):
    reader = vtkXdmfReader()
    reader.SetFileName(path)
    reader.UpdateInformation()
    info = reader.GetOutputInformation(0)
    times = list(info.Get(vtkStreamingDemandDrivenPipeline.TIME_STEPS()) or [])
    frames = []
    for t in times:
        reader.UpdateTimeStep(t)
        grid = reader.GetOutputDataObject(0)
        data = grid.GetPointData()
        arrays = {}
        for i in range(data.GetNumberOfArrays()):
            a = data.GetArray(i)
            arrays[a.GetName()] = {
                "type": a.GetDataTypeAsString(),
                "components": a.GetNumberOfComponents(),
                "values": values(a),
            }
        frames.append({
            "time": t,
            "class": grid.GetClassName(),
            "points": grid.GetNumberOfPoints(),
            "cells": grid.GetNumberOfCells(),
            "position": values(grid.GetPoints().GetData()),
            "arrays": arrays,
        })
    return {"times": times, "frames": frames}


def read_ply(path):
    reader = vtkPLYReader()
    reader.SetFileName(path)
    reader.Update()
    mesh = reader.GetOutput()
    triangles = []
    polys = mesh.GetPolys()
    polys.InitTraversal()
    ids = vtkIdList()
    while polys.GetNextCell(ids):
        triangles.append([ids.GetId(k) for k in range(ids.GetNumberOfIds())])
    normals = mesh.GetPointData().GetNormals()
    return {
        "points": mesh.GetNumberOfPoints(),
        "position": values(mesh.GetPoints().GetData()),
        "normals": values(normals) if normals is not None else None,
        "triangles": triangles,
    }


def main():
    if len(sys.argv) < 2:
        sys.exit("usage: vtk_read.py FRAMES.xdmf [MESH.ply ...]")
    out = {"vtk_xdmf": read_xdmf(sys.argv[1]), "vtk_ply": [read_ply(p) for p in sys.argv[2:]]}
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
