# plan_path.test: every request reads the newest map, so that the malformed map it publishes is
# read (and refused) by the next request whatever the machine's speed.
map_refresh_share: 1.0
