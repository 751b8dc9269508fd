# Published by the simulator when the drone's sphere touches the world geometry.
std_msgs/Header header           # stamp of the contact, frame "map"
geometry_msgs/Point position     # drone centre at contact (m)
string obstacle                  # what was hit: "tree 3 trunk", "ground", ...
uint32 count                     # collisions since the simulator started
