"""The one error type of the playback core: a message for the user and, where one helps, a hint."""


class PlaybackError(Exception):
    """A bag or a configuration that playback cannot use; ``str()`` names the problem."""

    def __init__(self, message, hint=None):
        super().__init__(message)
        self.message = message
        self.hint = hint

    def __str__(self):
        return self.message if not self.hint else "%s\n  hint: %s" % (self.message, self.hint)


def reindex_hint(path):
    return "the bag has no usable index (recording interrupted or file cut): repair it with " \
           "`rosbag reindex %s` (it writes %s.orig.bag as a backup), then play the repaired file" % (path, path)
