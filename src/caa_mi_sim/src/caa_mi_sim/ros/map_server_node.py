"""A map server: nav_msgs/OccupancyGrid from a map_server YAML + PGM, or from a world file.

Publishes: map (nav_msgs/OccupancyGrid, latched), map_metadata (nav_msgs/MapMetaData,
latched). Service: static_map (nav_msgs/GetMap), as map_server offers.
Parameters: ~map (a map_server YAML; a lab's own maps work) or ~world (a world YAML, whose
map is generated: the static map, or with ~ground_truth:=true everything, debris included);
~frame_id (map).
"""
import rospy
from nav_msgs.msg import MapMetaData, OccupancyGrid
from nav_msgs.srv import GetMap, GetMapResponse

from caa_mi.ros.master_watch import init_node
from caa_mi.ros.params import exit_on_help, fatal, private_param
from caa_mi_sim.ros.convert import occupancy_grid_message
from caa_mi_sim.world import WorldError, load_world, rasterize, read_map_server


def main():
    """Load the map, publish it latched and serve it until shutdown."""
    exit_on_help(__doc__)
    init_node("map_server")
    map_file, world_file = private_param("map", ""), private_param("world", "")
    if bool(map_file) == bool(world_file):
        fatal("set exactly one of ~map (a map_server YAML) and ~world (a world YAML)")
    try:
        if map_file:
            grid, source = read_map_server(map_file), map_file
        else:
            ground_truth = private_param("ground_truth", False)
            grid = rasterize(load_world(world_file), include_unmapped=bool(ground_truth))
            source = "%s (%s)" % (world_file, "ground truth" if ground_truth else "static map")
    except WorldError as error:
        fatal(str(error))
    msg = occupancy_grid_message(grid, rospy.Time.now(), private_param("frame_id", "map"))
    pub_map = rospy.Publisher("map", OccupancyGrid, queue_size=1, latch=True)
    pub_meta = rospy.Publisher("map_metadata", MapMetaData, queue_size=1, latch=True)
    pub_map.publish(msg)
    pub_meta.publish(msg.info)
    rospy.Service("static_map", GetMap, lambda _request: GetMapResponse(msg))
    rospy.loginfo("%s: %d x %d map at %.3f m/cell from %s on %s", rospy.get_name(), grid.width,
                  grid.height, grid.resolution, source, rospy.resolve_name("map"))
    rospy.spin()
