"""orchard_mapping: Python helpers of the scout-and-map mission (evaluation, plots)."""
