# The project's orchard configuration for leafy trees: an overlay of config/pcp.yaml (beyond the
# paper), perception.launch's default with season:=leafy. Measured on the default mission's clouds
# (848x480, 88 frames, 15 trees; README "Orchard configurations") and on make_dataset exports.
# Format of each comment: (type) what changes and why.
outliers:
  enabled: false        # (bool) the paper's 50-neighbour, 1-sigma filter (sec. 6) strips the sparse edge of a
                        #   leafy crown, its top included: heights 20-40 cm short; with the simulator's flying
                        #   pixels (camera/noise/flying_pixel_prob 0.5) the heights stay within 1.2 cm without it
cluster:
  merge_stacked: true   # (bool) the camera sees a leafy crown's front 0.2-0.4 m ahead of the trunk that enters it
                        #   from below: at the paper's 0.10 m (sec. 6) trunk and crown are two clusters, joined here
                        #   (a 0.20 m tolerance instead left a tree with 2 views of 7; 0.25 m joins neighbours)
ground:
  clearance: 0.15       # (double, m) points less than this above the RANSAC plane go with it: with a drip line,
                        #   clods and grass tufts along the rows (orchard_sim ground_clutter 1) the 0.10 m
                        #   clustering joined a row's stems and 28 % of the trees were seen whole, 100 % with it
height:
  reference: plane      # (offset|plane|local) the top above the RANSAC ground plane at the stem instead of the
                        #   extent + 0.30 m (sec. 6): the lowest trunk points are not the ground
