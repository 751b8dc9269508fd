# Overlay of config/pcp.yaml for close views of trunks (a handheld or low drone recording 1-2 m from
# the row, the crown out of view; beyond the paper): trunk diameters, no heights. Use it in place of
# a season overlay: perception.launch pcp_overlay:=$(rospack find orchard_pcp)/config/pcp_trunks.yaml,
# pcp_cli --params config/pcp_trunks.yaml. Measured on close views (README "Stems seen alone").
# Format of each comment: (type) what changes and why.
roi:
  half_angle_x_deg: 43.5  # (double, deg) the D435i depth stream's whole width (87 deg) instead of +-25: a stem
                          #   anywhere in the image is measured; the ROI's sides only decide whether a whole tree
                          #   is cut, and no tree is whole this close (162 stem views instead of 81, leafy, 110 frames)
outliers:
  enabled: false          # (bool) as the orchard configurations: the filter thins a stem's edges
ground:
  clearance: 0.15         # (double, m) as the orchard configurations: clutter at the stem base stays off the stem
height:
  reference: plane        # (offset|plane|local) the stem measured 0.30 m above the RANSAC plane
