"""Meshes sent inline (vertices and triangles, as MoveIt's shape_msgs/Mesh): written once as files of
the node's host, read back as any mesh file; a bad one refused naming its first problem."""

import numpy as np
import pytest

from manipulation_framework.runtime.meshes import MeshLoadError, load_mesh, write_inline_mesh

TETRAHEDRON = (
    [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]],
    [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
)


def test_an_inline_mesh_is_one_file_read_back_as_its_triangles(tmp_path):
    path = write_inline_mesh(*TETRAHEDRON, tmp_path)
    assert write_inline_mesh(*TETRAHEDRON, tmp_path) == path  # the same mesh: the same file
    assert len(list(tmp_path.iterdir())) == 1
    mesh = load_mesh(path)
    assert mesh.triangles.shape == (4, 3)
    corners = {tuple(np.round(c, 6)) for c in mesh.vertices[mesh.triangles].reshape(-1, 3)}
    assert corners == {tuple(c) for c in np.round(TETRAHEDRON[0], 6)}
    moved = write_inline_mesh(np.asarray(TETRAHEDRON[0]) + 0.5, TETRAHEDRON[1], tmp_path)
    assert moved != path


@pytest.mark.parametrize(
    "vertices, triangles, message",
    [
        (TETRAHEDRON[0], [[0, 1, 4]], r"triangle 0 has vertex index 4 out of range \(vertices: 4\)"),
        (TETRAHEDRON[0], [[0, -1, 2]], r"triangle 0 has vertex index -1 out of range"),
        ([[0.0, 0.0, float("nan")], *TETRAHEDRON[0][1:]], TETRAHEDRON[1], r"vertex 0 has NaN or inf"),
        (TETRAHEDRON[0], [], r"no triangles"),
        ([[0.0, 1.0]], [[0, 0, 0]], r"vertices must be points"),
    ],
)
def test_a_bad_inline_mesh_is_refused_naming_its_first_problem_and_writes_nothing(
    tmp_path, vertices, triangles, message
):
    with pytest.raises(MeshLoadError, match=r"box_mesh: " + message):
        write_inline_mesh(vertices, triangles, tmp_path / "meshes", what="box_mesh")
    assert not (tmp_path / "meshes").exists()
