"""World files and the maps generated from them."""
import numpy as np
import pytest

from caa_mi_sim.world import (FREE, OCCUPIED, UNKNOWN, WorldError, default_world_path,
                              load_world, parse_world, rasterize, read_map_server,
                              write_map_server)


@pytest.fixture(scope="module")
def arena():
    return load_world(default_world_path())


def occupied_at(grid, x, y):
    row, col = grid.world_to_cell(x, y)
    return grid.cells[row, col] == OCCUPIED


def test_arena_is_24_m_square_with_waypoints_in_order(arena):
    grid = rasterize(arena, include_unmapped=False)
    assert (grid.width, grid.height, grid.resolution) == (480, 480, 0.05)
    assert grid.origin == (-12.0, -12.0, 0.0)
    assert [w.name for w in arena.waypoints] == list("ABCDEF")
    assert sum(s.kind == "box" for s in arena.solids) == 10


def test_static_map_marks_walls_and_omits_unmapped(arena):
    static = rasterize(arena, include_unmapped=False)
    truth = rasterize(arena, include_unmapped=True)
    for x, y in [(-11.95, 0.0), (0.0, 11.95), (-4.0, -10.0), (-4.0, 3.0), (6.0, 4.0)]:  # walls
        assert occupied_at(static, x, y) and occupied_at(truth, x, y), (x, y)
    assert occupied_at(static, 0.0, 0.0)                        # the mapped column
    for solid in arena.solids:
        if solid.mapped:
            continue
        assert not occupied_at(static, *solid.center), solid.name  # debris and boxes
        assert occupied_at(truth, *solid.center), solid.name
    for x, y in [(-4.0, -8.0), (-8.0, -4.0), (4.0, 0.0)]:       # doorways are open
        assert not occupied_at(truth, x, y)
    for wp in arena.waypoints:
        assert not occupied_at(truth, *wp.position), wp.name
    assert not occupied_at(truth, *arena.robot_start[:2])


def test_rotated_box_rasterises_by_cell_centres():
    world = parse_world({"bounds": [0, 0, 4, 4], "resolution": 0.1,
                         "obstacles": [{"center": [2, 2], "size": [1.0, 0.2, 1], "yaw": 0.7854,
                                        "mapped": True}]})
    grid = rasterize(world, include_unmapped=False)
    assert occupied_at(grid, 2.3, 2.3) and occupied_at(grid, 1.7, 1.7)
    assert not occupied_at(grid, 2.3, 1.7)
    area = (grid.cells == OCCUPIED).sum() * 0.01
    assert area == pytest.approx(0.2, rel=0.25)


def test_map_server_round_trip(arena, tmp_path):
    grid = rasterize(arena, include_unmapped=False)
    grid.cells[0, :5] = UNKNOWN
    path = str(tmp_path / "arena.yaml")
    write_map_server(grid, path)
    back = read_map_server(path)
    assert back.origin == grid.origin and back.resolution == grid.resolution
    np.testing.assert_array_equal(back.cells, grid.cells)


def test_reads_ascii_pgm_with_comments_and_negate(tmp_path):
    (tmp_path / "m.pgm").write_text("P2\n# a comment\n3 2\n255\n0 254 205\n254 254 0\n")
    (tmp_path / "m.yaml").write_text("image: m.pgm\nresolution: 0.5\norigin: [1, 2, 0]\n"
                                     "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    grid = read_map_server(str(tmp_path / "m.yaml"))
    # Row 0 of the grid is the bottom row of the image.
    assert grid.cells.tolist() == [[FREE, FREE, OCCUPIED], [OCCUPIED, FREE, UNKNOWN]]
    (tmp_path / "n.yaml").write_text("image: m.pgm\nresolution: 0.5\norigin: [1, 2, 0]\n"
                                     "negate: 1\n")
    assert read_map_server(str(tmp_path / "n.yaml")).cells[0].tolist() == [OCCUPIED, OCCUPIED,
                                                                            FREE]


@pytest.mark.parametrize("data,message", [
    ({}, "missing 'bounds'"),
    ({"bounds": [0, 0, 1]}, "bounds: expected a list of 4 numbers"),
    ({"bounds": [0, 0, 1, 1], "walls": [[0, 0, 0, 0]]}, "walls[0] has zero length"),
    ({"bounds": [0, 0, 1, 1], "obstacles": [{"center": [0, 0], "size": [1, 1]}]},
     "obstacles[0].size: expected a list of 3 numbers"),
    ({"bounds": [0, 0, 1, 1], "boxes": [{"waypoint": "Z", "center": [0, 0]}]},
     "unknown waypoint 'Z'"),
    ({"bounds": [0, 0, 1, 1], "robot": {"start": [5, 5, 0]}}, "outside the bounds"),
    ({"bounds": [0, 0, 1, 1], "resolution": -1}, "resolution: -1 must be a positive number"),
])
def test_bad_world_files(data, message):
    with pytest.raises(WorldError) as raised:
        parse_world(data, "w.yaml")
    assert message in str(raised.value)


def test_unreadable_files(tmp_path):
    with pytest.raises(WorldError, match="cannot read"):
        load_world(str(tmp_path / "absent.yaml"))
    (tmp_path / "bad.yaml").write_text("bounds: [0, 0\n")
    with pytest.raises(WorldError, match="not valid YAML"):
        load_world(str(tmp_path / "bad.yaml"))
    (tmp_path / "img.yaml").write_text("image: none.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n")
    with pytest.raises(WorldError, match="cannot read image"):
        read_map_server(str(tmp_path / "img.yaml"))


def test_footprint_overlapping_an_obstacle_with_its_centre_free(arena):
    """The shelf spans x -11.1 .. -10.5: a robot centred 0.4 m from it overlaps it
    lengthwise (half-length 0.495 m) but not sideways (half-width 0.335 m)."""
    truth = rasterize(arena, include_unmapped=True)
    assert not occupied_at(truth, -10.1, 0.0)
    problem = truth.footprint_problem(-10.1, 0.0, 0.0, 0.99, 0.67)
    assert problem and "overlaps an obstacle" in problem
    assert truth.footprint_problem(-10.1, 0.0, np.pi / 2, 0.99, 0.67) is None
    assert "overlaps an obstacle" in truth.footprint_problem(11.5, 5.0, 0.0, 0.99, 0.67)
    assert "leaves the world" in truth.footprint_problem(12.5, 5.0, 0.0, 0.99, 0.67)
    assert truth.footprint_problem(*arena.robot_start, 0.99, 0.67) is None
