"""The drone's flight client, shared by nodes/scout_and_map and nodes/mission: the drone's fly_to
action and services (drone), the mapping services it calls (mapping_client), the scouting flight
(scouting), the localisation report (localisation_report) and the parameters of the flight
(scout_params). Every ROS name it uses is relative (names)."""
