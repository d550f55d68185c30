# A posed body as a triangle mesh with fixed topology, for skinned bodies from an upstream node.
# Positions are in header.frame_id (z-up, REP-103), header.stamp is the pose's time.
std_msgs/Header header
geometry_msgs/Point[] vertices       # m
uint32[] triangles                   # 3 vertex indices per triangle; may be empty after the first
                                     # message of a stream, meaning "same as before"
