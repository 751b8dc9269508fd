"""Python side of orchard_pcp: evaluation frames, PCD I/O and the section 8 evaluation."""
