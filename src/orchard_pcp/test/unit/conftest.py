"""pytest: orchard_pcp's Python module (and orchard_sim's, for rendering) from the source tree."""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
for path in (os.path.join(HERE, "..", "..", "src"), os.path.join(HERE, "..", "..", "..", "orchard_sim", "src")):
    path = os.path.abspath(path)
    if os.path.isdir(path) and path not in sys.path:
        sys.path.insert(0, path)
