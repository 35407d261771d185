# Franka Panda #1 calibrated without any external device (MUKCa data: a ball on the flange seated
# by hand in two sockets 50 mm apart, three placements of the socket tool; MIT, read
# data/real/mukca_pivot/SOURCE.txt). The first fits calibrate on ONE placement (two pivot blocks and
# the known 50 mm distance, campaign files in data/real/mukca_pivot/campaigns) and are judged on the
# two others the way MUKCa reports it: the mean distance of each row's ball centre to its socket's
# centroid (pivot consistency) and the socket distance against 50 mm. The 'all but' fits calibrate
# on two placements (four sockets, two distances) and are judged on the third. Then: MUKCa's own
# regularizer as a prior, the joint scale (forced, or selected from the training data), and the
# in-sample floor (docs/measurements.md, "Real data: MUKCa").
# Model: URDF joint-origin errors of panda_link0 -> ball_link + the tool point (ball offset).
# Run: optcal run problems/mukca_panda_pivot.yaml -o out/mukca_panda
name: mukca-panda-pivot
kind: campaign
robot: data/real/mukca_pivot/panda.urdf
chain: panda_link0:ball_link
tool: true
params: all
iterations: 300
fits:
  - {label: front, train: data/real/mukca_pivot/campaigns/panda_1_front.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_back-high.yaml, data/real/mukca_pivot/campaigns/panda_1_right.yaml]}
  - {label: back-high, train: data/real/mukca_pivot/campaigns/panda_1_back-high.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_front.yaml, data/real/mukca_pivot/campaigns/panda_1_right.yaml]}
  - {label: right, train: data/real/mukca_pivot/campaigns/panda_1_right.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_front.yaml, data/real/mukca_pivot/campaigns/panda_1_back-high.yaml]}
  - {label: all but front, train: data/real/mukca_pivot/campaigns/panda_1_without_front.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_front.yaml]}
  - {label: all but back-high, train: data/real/mukca_pivot/campaigns/panda_1_without_back-high.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_back-high.yaml]}
  - {label: all but right, train: data/real/mukca_pivot/campaigns/panda_1_without_right.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_right.yaml]}
  # MUKCa's own protocol (its calibrate_fk/parameter_optimizer.py): the same model class (every joint
  # origin's x, y, z, roll, pitch, yaw and the ball offset; optcal's joint offsets are redundant with
  # them) and its regularizer 1e-4 x sum (p - p_nominal)^2, which for 0.1 mm seating noise and ~60 rows
  # per placement is a prior of 1.3 mm / 1.3 mrad on every joint error (optcal.measures.prior).
  - {label: front + MUKCa prior, train: data/real/mukca_pivot/campaigns/panda_1_front.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_back-high.yaml, data/real/mukca_pivot/campaigns/panda_1_right.yaml], prior: {length: 0.0013, angle: 0.0013}}
  - {label: back-high + MUKCa prior, train: data/real/mukca_pivot/campaigns/panda_1_back-high.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_front.yaml, data/real/mukca_pivot/campaigns/panda_1_right.yaml], prior: {length: 0.0013, angle: 0.0013}}
  - {label: right + MUKCa prior, train: data/real/mukca_pivot/campaigns/panda_1_right.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_front.yaml, data/real/mukca_pivot/campaigns/panda_1_back-high.yaml], prior: {length: 0.0013, angle: 0.0013}}
  # joint scale errors (angle = (1 + scale) x command): a two-placement fit with them
  - {label: all but front + scale, train: data/real/mukca_pivot/campaigns/panda_1_without_front.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_front.yaml], params: "all,scale"}
  - {label: all but back-high + scale, train: data/real/mukca_pivot/campaigns/panda_1_without_back-high.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_back-high.yaml], params: "all,scale"}
  - {label: all but right + scale, train: data/real/mukca_pivot/campaigns/panda_1_without_right.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_right.yaml], params: "all,scale"}
  # the joint scale only where the training campaign selects it (optcal.study.campaign_select): its
  # nested F test (alpha 0.01) finds the extra terms significant AND the workspace risk (Mallows' Cp
  # over joint configurations uniform in the limits) finds that they change the predictions by more
  # than the prediction variance they add; chosen from the training data alone
  - {label: front + scale if selected, train: data/real/mukca_pivot/campaigns/panda_1_front.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_back-high.yaml, data/real/mukca_pivot/campaigns/panda_1_right.yaml], candidate: {params: "all,scale"}}
  - {label: back-high + scale if selected, train: data/real/mukca_pivot/campaigns/panda_1_back-high.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_front.yaml, data/real/mukca_pivot/campaigns/panda_1_right.yaml], candidate: {params: "all,scale"}}
  - {label: right + scale if selected, train: data/real/mukca_pivot/campaigns/panda_1_right.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_front.yaml, data/real/mukca_pivot/campaigns/panda_1_back-high.yaml], candidate: {params: "all,scale"}}
  - {label: all but front + scale if selected, train: data/real/mukca_pivot/campaigns/panda_1_without_front.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_front.yaml], candidate: {params: "all,scale"}}
  - {label: all but back-high + scale if selected, train: data/real/mukca_pivot/campaigns/panda_1_without_back-high.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_back-high.yaml], candidate: {params: "all,scale"}}
  - {label: all but right + scale if selected, train: data/real/mukca_pivot/campaigns/panda_1_without_right.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_right.yaml], candidate: {params: "all,scale"}}
  # in-sample floor: every placement in the fit, judged on each (no held-out figure of this model can
  # be expected below what it reaches on its own training placements)
  - {label: all (in-sample floor), train: data/real/mukca_pivot/campaigns/panda_1_all.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_front.yaml, data/real/mukca_pivot/campaigns/panda_1_back-high.yaml, data/real/mukca_pivot/campaigns/panda_1_right.yaml]}
  - {label: all + scale (in-sample floor), train: data/real/mukca_pivot/campaigns/panda_1_all.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_front.yaml, data/real/mukca_pivot/campaigns/panda_1_back-high.yaml, data/real/mukca_pivot/campaigns/panda_1_right.yaml], params: "all,scale"}
published: {value: 0.000347, what: "MUKCa README, Panda test pivot consistency (its own train/test split)"}
