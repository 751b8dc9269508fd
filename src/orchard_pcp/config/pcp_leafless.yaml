# The project's orchard configuration for leafless trees: an overlay of config/pcp.yaml (beyond the
# paper), perception.launch's default with season:=leafless. Measured on make_dataset exports and the
# fusion rostest's row (README "Orchard configurations").
# Format of each comment: (type) what changes and why.
outliers:
  enabled: false        # (bool) the paper's 50-neighbour, 1-sigma filter (sec. 6) removes the thin top shoots
                        #   of a bare tree: heights 10-30 cm short; with the simulator's flying pixels
                        #   (camera/noise/flying_pixel_prob 0.5) the heights stay within 0.6 cm without it
ground:
  clearance: 0.15       # (double, m) points less than this above the RANSAC plane go with it: with a drip line,
                        #   clods and grass tufts along the rows (orchard_sim ground_clutter 1) the 0.10 m
                        #   clustering joined a row's stems and 28 % of the trees were seen whole, 100 % with it
height:
  reference: plane      # (offset|plane|local) the top above the RANSAC ground plane at the stem instead of the
                        #   extent + 0.30 m (sec. 6): the lowest trunk points are not the ground
