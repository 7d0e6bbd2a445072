# The disaster-response arena: 24 m x 24 m, nine rooms joined by 2 m doorways, debris and
# cardboard boxes. Copy and edit this file to make your own world; every map and the
# simulation are generated from it. Units: metres and radians, frame "map" (REP 103/105),
# the origin at the arena's centre.
name: disaster_arena
bounds: [-12.0, -12.0, 12.0, 12.0]   # min x, min y, max x, max y of the map
resolution: 0.05                     # m per map cell
wall_height: 1.2
wall_thickness: 0.2

# Walls are segments [x1, y1, x2, y2]; they are always in the static map.
walls:
  # outer walls
  - [-12, -12, 12, -12]
  - [12, -12, 12, 12]
  - [12, 12, -12, 12]
  - [-12, 12, -12, -12]
  # x = -4 and x = 4, doorways around y = -8, 0, 8
  - [-4, -12, -4, -9]
  - [-4, -7, -4, -1]
  - [-4, 1, -4, 7]
  - [-4, 9, -4, 12]
  - [4, -12, 4, -9]
  - [4, -7, 4, -1]
  - [4, 1, 4, 7]
  - [4, 9, 4, 12]
  # y = -4 and y = 4, doorways around x = -8, 0, 8
  - [-12, -4, -9, -4]
  - [-7, -4, -1, -4]
  - [1, -4, 7, -4]
  - [9, -4, 12, -4]
  - [-12, 4, -9, 4]
  - [-7, 4, -1, 4]
  - [1, 4, 7, 4]
  - [9, 4, 12, 4]

# Obstacles are boxes: centre [x, y], size [x, y, z], yaw. mapped: true puts one in the
# static map (large structures); mapped: false ones (debris) only the laser reveals.
obstacles:
  - {name: collapsed_column, center: [0.0, 0.0], size: [1.2, 1.2, 1.5], yaw: 0.4, mapped: true}
  - {name: vehicle, center: [8.5, 8.0], size: [2.4, 1.4, 1.4], yaw: 0.0, mapped: true}
  - {name: shelf, center: [-10.8, 0.0], size: [0.6, 3.0, 1.5], yaw: 0.0, mapped: true}
  - {name: rubble_1, center: [-8.0, 2.0], size: [0.8, 0.6, 0.6], yaw: 0.3, mapped: false}
  - {name: rubble_2, center: [2.5, -8.5], size: [1.0, 0.5, 0.5], yaw: -0.5, mapped: false}
  - {name: rubble_3, center: [7.0, -1.5], size: [0.7, 0.7, 0.6], yaw: 0.8, mapped: false}
  - {name: beam, center: [-2.0, 8.5], size: [2.0, 0.3, 0.5], yaw: 0.2, mapped: false}
  - {name: rubble_4, center: [-8.5, -6.0], size: [0.6, 0.6, 0.5], yaw: 0.0, mapped: false}

# The operator's primary task: visit the waypoints in this order and count the boxes.
waypoints:
  - {name: A, position: [-8.0, 8.0]}
  - {name: B, position: [0.0, 8.0]}
  - {name: C, position: [8.0, 1.5]}
  - {name: D, position: [8.0, -8.0]}
  - {name: E, position: [0.0, -8.0]}
  - {name: F, position: [-8.0, -1.5]}

# Cardboard boxes near the waypoints (unmapped): centre [x, y], edge length.
boxes:
  - {waypoint: A, center: [-9.5, 9.5], size: 0.5}
  - {waypoint: A, center: [-6.8, 9.8], size: 0.5}
  - {waypoint: B, center: [1.5, 10.0], size: 0.5}
  - {waypoint: C, center: [9.8, 2.5], size: 0.5}
  - {waypoint: C, center: [10.2, 0.2], size: 0.5}
  - {waypoint: C, center: [6.5, 2.8], size: 0.5}
  - {waypoint: D, center: [9.5, -10.0], size: 0.5}
  - {waypoint: E, center: [-1.5, -10.2], size: 0.5}
  - {waypoint: E, center: [1.8, -6.5], size: 0.5}
  - {waypoint: F, center: [-10.0, -2.8], size: 0.5}

robot:
  start: [-8.0, -9.0, 1.5708]   # x, y, yaw
