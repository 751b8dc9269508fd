"""The mission's recording gate, one name for the mission, its bag and playback (ROS-free).

The mission publishes it at each switch of a data-collection hover, stamped with the switch's time;
the bag recorder writes it into the mission bag; playback replays it; tree_fusion counts a frame
when the gate was open at the frame's stamp.
"""
GATE_TOPIC = "/mission/recording"
GATE_TYPE = "orchard_msgs/RecordingGate"
