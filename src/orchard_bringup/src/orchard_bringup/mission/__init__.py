"""The mission executive's ROS-free core (issue 4, part 2): states and transitions (states), the
configuration (config), geometry of waypoints and paths (geometry), the plan retry policy
(planning), the bookkeeping that becomes mission.json (record), the state machine itself
(executive) and the top-view figure (top_view). The ROS side lives in ros_io/ and nodes/mission."""
