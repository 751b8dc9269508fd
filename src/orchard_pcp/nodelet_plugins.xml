<library path="lib/liborchard_pcp_nodelet">
  <class name="orchard_pcp/PcpNodelet" type="orchard_pcp::PcpNodelet" base_class_type="nodelet::Nodelet">
    <description>The paper's point cloud pipeline (sec. 6): PointCloud2 or depth image + camera_info in,
      orchard_msgs/TreeDetectionArray, markers and per-stage debug clouds out.</description>
  </class>
</library>
