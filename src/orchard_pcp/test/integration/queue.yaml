# Tests play a bag faster than the paper's chain runs on a loaded machine: keep every frame.
queue_size: 100  # (int, -, [1, 100]) input queue of the nodelet: every message of the test is taken
