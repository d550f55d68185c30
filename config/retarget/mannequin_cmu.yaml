# Retargeting map: the CMU motion capture skeleton (the BVH conversion in data/mocap/: metres,
# Y up, the subject facing +Z with its left on +X) onto the hood_cloth mannequin
# (assets/mannequin.h: REP-103, root link pelvis, arms in a 30 degree A-pose at q = 0).
# Read by hood_cloth::RetargetMap (include/hood_cloth/mocap/retarget.h, which describes the
# method); used by hood_bvh_to_bag.
#
# Each bone makes the world rotation of a URDF link follow that of a BVH joint. The rest-pose
# alignment comes from the bone directions below (BVH joint -> bvh_tip in the BVH rest pose,
# link -> link_tip or link_direction at q = 0): the CMU rest pose has the legs 20 degrees apart
# and the arms hanging straight down, the mannequin's legs are straight and its arms 30 degrees
# out, and these directions absorb the difference. The URDF joints between two mapped links are
# fitted to the relative rotation by least squares within their limits. Not mapped: the CMU
# LHipJoint / RHipJoint, lowerback, lowerneck and collar joints (zero-length or folded into the
# next mapped bone's world rotation), the toes, fingers and thumbs (the mannequin has none).
name: mannequin_cmu
bvh:
  units: 1.0                          # metres per BVH unit (these files are in metres)
  axes: {forward: z, left: x, up: y}  # which BVH axis points forward, left, up
root:
  link: pelvis
  bvh: Hips
  bvh_tip: Chest                      # up the spine
  link_tip: abdomen
  lateral: {bvh: [RightHip, LeftHip], link: [right_thigh, left_thigh]}  # the hip line: twist
bones:
  # Spine. CMU's Chest (11 cm above the hips) and Chest2 (22 cm) drive the abdomen (lumbar
  # joint 10 cm above the pelvis origin) and the chest (thoracic joint 30 cm).
  - {link: abdomen, bvh: Chest, bvh_tip: Chest2, link_tip: chest}
  - link: chest
    bvh: Chest2
    bvh_tip: Neck
    link_tip: neck
    lateral: {bvh: [RightShoulder, LeftShoulder], link: [right_upper_arm, left_upper_arm]}
  - {link: neck, bvh: Neck, bvh_tip: Head, link_tip: head}
  - {link: head, bvh: Head, bvh_tip: Head_End, link_direction: [0, 0, 1]}
  # Arms (the collar rotations fold into the upper arm's). The CMU elbow bends about one axis,
  # yawed 30 degrees from the mannequin's at rest (its rest arm is twisted): `hinge` matches the
  # elbow axis estimated from the clip to the mannequin's elbow axis, which sets the twist of
  # the upper arm and forearm. The mannequin has no forearm rotation, so the hands cannot follow
  # the captured pronation: a low twist_weight points them the captured way instead.
  - {link: left_upper_arm, bvh: LeftShoulder, bvh_tip: LeftElbow, link_tip: left_forearm,
     hinge: LeftElbow}
  - {link: left_forearm, bvh: LeftElbow, bvh_tip: LeftWrist, link_tip: left_hand, hinge: LeftElbow}
  - {link: left_hand, bvh: lhand, bvh_tip: LFingers, link_direction: [0, 0, -1], twist_weight: 0.3}
  - {link: right_upper_arm, bvh: RightShoulder, bvh_tip: RightElbow, link_tip: right_forearm,
     hinge: RightElbow}
  - {link: right_forearm, bvh: RightElbow, bvh_tip: RightWrist, link_tip: right_hand,
     hinge: RightElbow}
  - {link: right_hand, bvh: rhand, bvh_tip: RFingers, link_direction: [0, 0, -1],
     twist_weight: 0.3}
  # Legs. The foot direction: the captured ankle -> toe joint vector points 12-15 degrees below
  # the horizontal while the foot is flat on the floor (stance frames of both clips), so that
  # vector maps onto the mannequin's flat foot.
  - {link: left_thigh, bvh: LeftHip, bvh_tip: LeftKnee, link_tip: left_shin}
  - {link: left_shin, bvh: LeftKnee, bvh_tip: LeftAnkle, link_tip: left_foot}
  - {link: left_foot, bvh: LeftAnkle, bvh_tip: LeftToe, link_direction: [0.974, 0, -0.225]}
  - {link: right_thigh, bvh: RightHip, bvh_tip: RightKnee, link_tip: right_shin}
  - {link: right_shin, bvh: RightKnee, bvh_tip: RightAnkle, link_tip: right_foot}
  - {link: right_foot, bvh: RightAnkle, bvh_tip: RightToe, link_direction: [0.974, 0, -0.225]}
# Root translation scale: mannequin leg (pelvis -> left foot, 0.920 m of joint offsets) over the
# captured leg (Hips -> LeftAnkle).
scale_reference: {bvh: LeftAnkle, link: left_foot}
# Lift the root so that the median over frames of the lowest sole point is on the floor (z = 0);
# the sole points are the bottoms of the mannequin's heel and toe spheres.
floor: auto
sole_points:
  - {link: left_foot, point: [-0.025, 0, -0.07]}
  - {link: left_foot, point: [0.15, 0, -0.07]}
  - {link: right_foot, point: [-0.025, 0, -0.07]}
  - {link: right_foot, point: [0.15, 0, -0.07]}
# Start above the world origin facing +x, where the garments are designed to be put on.
align_start: true
# The mannequin's rest root pose (Mannequin::rest_root), where the lead-in starts.
rest_root: {xyz: [0, 0, 0.95], rpy: [0, 0, 0]}
# Body self-contact. The captured subject's hands brush its hips and thighs while walking; the
# mannequin's hips are wider, so the same arm pose put the left hand up to 76 mm inside the
# pelvis and thigh (CMU 131_02), where no cloth between them can stay outside both. Each arm is
# turned out at the shoulder by the least angle that keeps its forearm and hand `margin` outside
# these links, smoothed over +-`smoothing` s (hood_cloth::keep_links_clear, mocap/clearance.h).
# The last rule is for 131_01's kneel, where the right forearm rests on the raised right thigh
# and with the mannequin's proportions went 57-61 mm into it for about 5 frames (turning the arm
# out by max_angle gains 4 mm; raising it forward as a second rule gained 30 mm and disturbed
# other frames). Un-flexing the hip by the least angle that keeps the thigh, beyond 6 cm from
# the hip joint, `margin` below the forearm and hand separates them (up to 19 degrees in 36
# frames of the kneel). It comes after the arm rules so that it only meets what they left (a
# hand brushing the thigh while walking is the arm's to clear); 131_02 has no frame for it.
clearance:
  margin: 0.01      # m
  smoothing: 0.25   # s
  max_angle: 0.5    # rad per rule
  rules:
    - {joint: left_shoulder_abduction, links: [left_forearm, left_hand],
       obstacles: [pelvis, abdomen, left_thigh]}
    - {joint: right_shoulder_abduction, links: [right_forearm, right_hand],
       obstacles: [pelvis, abdomen, right_thigh]}
    - {joint: left_shoulder_abduction, links: [left_upper_arm], obstacles: [chest, abdomen],
       ignore_within: 0.10, margin: 0.015}
    - {joint: right_shoulder_abduction, links: [right_upper_arm], obstacles: [chest, abdomen],
       ignore_within: 0.10, margin: 0.015}
    - {joint: right_hip_flexion, direction: -1, links: [right_thigh],
       obstacles: [right_forearm, right_hand], ignore_within: 0.06}
