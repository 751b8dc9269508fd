<library path="lib/liborchard_mapping_nodelets">
  <class name="orchard_mapping/OctomapServerNodelet" type="orchard_mapping::OctomapServerNodelet"
         base_class_type="nodelet::Nodelet">
    <description>OctoMap mapping in the style of octomap_server (paper section 4.2): PointCloud2 in,
      /octomap_binary, /octomap_point_cloud_centers, /occupied_cells_vis_array, /projected_map out.</description>
  </class>
</library>
