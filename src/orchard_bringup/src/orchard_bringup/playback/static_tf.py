"""The playback's /tf_static: every static transform seen so far, one per child frame (ROS-free).

/tf_static is latched with one message: a later publication replaces the earlier one for a late
subscriber, so each publication carries all transforms, the latest per child frame, sorted.
"""


class StaticTransforms:
    def __init__(self):
        self.by_child = {}     # child frame -> TransformStamped

    def merge(self, transforms):
        """Adds ``transforms``; returns all of them, sorted by child frame."""
        for t in transforms:
            self.by_child[t.child_frame_id] = t
        return [self.by_child[k] for k in sorted(self.by_child)]
