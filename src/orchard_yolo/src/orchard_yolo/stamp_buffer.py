"""StampBuffer: the latest few stamped items (aligned depth images), looked up by the stamp nearest
to another message's (the colour image's).

The detector takes ~0.2 s per image: by the time it handles a colour image, newer depth images have
arrived. Pairing by stamp, not "the latest", gives each image its own depth, live as from a bag.
"""
from collections import deque


class StampBuffer:
    def __init__(self, maxlen):
        if int(maxlen) < 1:
            raise ValueError("StampBuffer needs maxlen >= 1, got %r" % (maxlen,))
        self.items = deque(maxlen=int(maxlen))

    def add(self, stamp, item):
        """stamp: seconds (float)."""
        self.items.append((float(stamp), item))

    def has_at_or_after(self, stamp):
        """Whether an item stamped at or after ``stamp`` is held: the nearest to ``stamp`` is then
        final (items arrive in stamp order, and later ones are farther)."""
        return bool(self.items) and max(s for s, _ in self.items) >= float(stamp)

    def nearest(self, stamp, max_age):
        """(item, |stamp difference|) of the item stamped nearest to `stamp`; (None, difference) when
        it is more than max_age s away, (None, None) when the buffer is empty."""
        if not self.items:
            return None, None
        s, item = min(self.items, key=lambda it: abs(it[0] - float(stamp)))
        age = abs(s - float(stamp))
        return (item if age <= max_age else None), age
