"""``rosrun caa_mi_sim world_maps``: write a world's maps in map_server format."""
import argparse
import os
import sys

from caa_mi_sim.world import WorldError, load_world, rasterize, write_map_server


def main(argv=None):
    """Entry point; returns the exit status."""
    parser = argparse.ArgumentParser(
        prog="world_maps",
        description="Write the static map (walls and mapped obstacles) and the ground-truth "
                    "map (everything) of a world file as map_server YAML + PGM.")
    parser.add_argument("world", help="world YAML, e.g. worlds/arena.yaml")
    parser.add_argument("outdir", help="directory for NAME.yaml/.pgm and NAME_ground_truth.*")
    args = parser.parse_args(argv)
    try:
        world = load_world(args.world)
    except WorldError as error:
        print("world_maps: error: %s" % error, file=sys.stderr)
        return 2
    os.makedirs(args.outdir, exist_ok=True)
    for suffix, unmapped in (("", False), ("_ground_truth", True)):
        path = os.path.join(args.outdir, world.name + suffix + ".yaml")
        write_map_server(rasterize(world, include_unmapped=unmapped), path)
        print(path)
    return 0
