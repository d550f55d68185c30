# One garment's simulated state at one body frame, for manipulation pipelines.
# Positions and vectors are in header.frame_id (z-up, REP-103); header.stamp is the stamp of the
# body frame this state answers.
std_msgs/Header header
string garment_name
geometry_msgs/Point[] vertices       # m
geometry_msgs/Vector3[] normals      # unit, area-weighted vertex normals
geometry_msgs/Vector3[] velocities   # m/s
uint32[] triangles                   # 3 vertex indices per triangle, counter-clockwise
