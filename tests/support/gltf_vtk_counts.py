"""Reads a .glb with VTK's vtkGLTFReader and prints what it found:
"BLOCKS POINTS CELLS XMIN XMAX YMIN YMAX ZMIN ZMAX" (points and cells summed over the
blocks, bounds over all of them). Used by tests/test_gltf.cpp; needs python3-vtk9."""
import sys

from vtkmodules.vtkIOGeometry import vtkGLTFReader
from vtkmodules.vtkCommonDataModel import vtkPolyData


def main(path):
    reader = vtkGLTFReader()
    reader.SetFileName(path)
    reader.Update()
    output = reader.GetOutput()
    it = output.NewIterator()
    it.InitTraversal()
    blocks = points = cells = 0
    bounds = [float("inf"), float("-inf")] * 3
    while not it.IsDoneWithTraversal():
        block = it.GetCurrentDataObject()
        if isinstance(block, vtkPolyData):
            blocks += 1
            points += block.GetNumberOfPoints()
            cells += block.GetNumberOfCells()
            b = block.GetBounds()
            for k in range(3):
                bounds[2 * k] = min(bounds[2 * k], b[2 * k])
                bounds[2 * k + 1] = max(bounds[2 * k + 1], b[2 * k + 1])
        it.GoToNextItem()
    print(blocks, points, cells, " ".join(repr(b) for b in bounds))


if __name__ == "__main__":
    main(sys.argv[1])
