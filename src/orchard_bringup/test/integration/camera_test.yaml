# Simulated D435i for scout_and_map.test: the simulator's defaults (orchard_sim config/camera.yaml)
# except the aligned-depth stream, which mapping does not use (one ray cast less per frame).
publish_aligned_depth: false   # (bool) publish /camera/aligned_depth_to_color/image_raw
