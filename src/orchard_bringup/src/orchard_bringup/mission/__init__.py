"""The mission executive's ROS-free core: states and transitions (states), the
configuration (config), geometry of waypoints and paths (geometry), the plan retry policy
(planning), the bookkeeping that becomes mission.json (record), the state machine itself
(executive) and the top-view figure (top_view). The ROS side lives in ros_io/ and nodes/mission."""
