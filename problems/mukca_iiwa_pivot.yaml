# KUKA LBR iiwa 14 calibrated from the MUKCa pivot data (see mukca_panda_pivot.yaml; MIT, read
# data/real/mukca_pivot/SOURCE.txt): calibrated on one socket-tool placement, judged on the others.
# Run: optcal run problems/mukca_iiwa_pivot.yaml -o out/mukca_iiwa
name: mukca-iiwa-pivot
kind: campaign
robot: data/real/mukca_pivot/iiwa14.urdf
chain: base_link:ball_link
tool: true
params: all
iterations: 300
fits:
  - {label: front, train: data/real/mukca_pivot/campaigns/kuka_14_front.yaml, test: [data/real/mukca_pivot/campaigns/kuka_14_left_back.yaml, data/real/mukca_pivot/campaigns/kuka_14_raised_left.yaml]}
  - {label: left_back, train: data/real/mukca_pivot/campaigns/kuka_14_left_back.yaml, test: [data/real/mukca_pivot/campaigns/kuka_14_front.yaml, data/real/mukca_pivot/campaigns/kuka_14_raised_left.yaml]}
  - {label: raised_left, train: data/real/mukca_pivot/campaigns/kuka_14_raised_left.yaml, test: [data/real/mukca_pivot/campaigns/kuka_14_front.yaml, data/real/mukca_pivot/campaigns/kuka_14_left_back.yaml]}
  - {label: all but front, train: data/real/mukca_pivot/campaigns/kuka_14_without_front.yaml, test: [data/real/mukca_pivot/campaigns/kuka_14_front.yaml]}
  - {label: all but left_back, train: data/real/mukca_pivot/campaigns/kuka_14_without_left_back.yaml, test: [data/real/mukca_pivot/campaigns/kuka_14_left_back.yaml]}
  - {label: all but raised_left, train: data/real/mukca_pivot/campaigns/kuka_14_without_raised_left.yaml, test: [data/real/mukca_pivot/campaigns/kuka_14_raised_left.yaml]}
  # MUKCa's own protocol (its calibrate_fk/parameter_optimizer.py): the same model class (every joint
  # origin's x, y, z, roll, pitch, yaw and the ball offset; optcal's joint offsets are redundant with
  # them) and its regularizer 1e-4 x sum (p - p_nominal)^2, which for 0.1 mm seating noise and ~60 rows
  # per placement is a prior of 1.3 mm / 1.3 mrad on every joint error (optcal.measures.prior).
  - {label: front + MUKCa prior, train: data/real/mukca_pivot/campaigns/kuka_14_front.yaml, test: [data/real/mukca_pivot/campaigns/kuka_14_left_back.yaml, data/real/mukca_pivot/campaigns/kuka_14_raised_left.yaml], prior: {length: 0.0013, angle: 0.0013}}
  - {label: left_back + MUKCa prior, train: data/real/mukca_pivot/campaigns/kuka_14_left_back.yaml, test: [data/real/mukca_pivot/campaigns/kuka_14_front.yaml, data/real/mukca_pivot/campaigns/kuka_14_raised_left.yaml], prior: {length: 0.0013, angle: 0.0013}}
  - {label: raised_left + MUKCa prior, train: data/real/mukca_pivot/campaigns/kuka_14_raised_left.yaml, test: [data/real/mukca_pivot/campaigns/kuka_14_front.yaml, data/real/mukca_pivot/campaigns/kuka_14_left_back.yaml], prior: {length: 0.0013, angle: 0.0013}}
  # joint scale errors (angle = (1 + scale) x command): a two-placement fit with them
  - {label: all but front + scale, train: data/real/mukca_pivot/campaigns/kuka_14_without_front.yaml, test: [data/real/mukca_pivot/campaigns/kuka_14_front.yaml], params: "all,scale"}
  - {label: all but left_back + scale, train: data/real/mukca_pivot/campaigns/kuka_14_without_left_back.yaml, test: [data/real/mukca_pivot/campaigns/kuka_14_left_back.yaml], params: "all,scale"}
  - {label: all but raised_left + scale, train: data/real/mukca_pivot/campaigns/kuka_14_without_raised_left.yaml, test: [data/real/mukca_pivot/campaigns/kuka_14_raised_left.yaml], params: "all,scale"}
  # the joint scale only where the training campaign selects it (optcal.study.campaign_select): its
  # nested F test (alpha 0.01) finds the extra terms significant AND the workspace risk (Mallows' Cp
  # over joint configurations uniform in the limits) finds that they change the predictions by more
  # than the prediction variance they add; chosen from the training data alone
  - {label: front + scale if selected, train: data/real/mukca_pivot/campaigns/kuka_14_front.yaml, test: [data/real/mukca_pivot/campaigns/kuka_14_left_back.yaml, data/real/mukca_pivot/campaigns/kuka_14_raised_left.yaml], candidate: {params: "all,scale"}}
  - {label: left_back + scale if selected, train: data/real/mukca_pivot/campaigns/kuka_14_left_back.yaml, test: [data/real/mukca_pivot/campaigns/kuka_14_front.yaml, data/real/mukca_pivot/campaigns/kuka_14_raised_left.yaml], candidate: {params: "all,scale"}}
  - {label: raised_left + scale if selected, train: data/real/mukca_pivot/campaigns/kuka_14_raised_left.yaml, test: [data/real/mukca_pivot/campaigns/kuka_14_front.yaml, data/real/mukca_pivot/campaigns/kuka_14_left_back.yaml], candidate: {params: "all,scale"}}
  - {label: all but front + scale if selected, train: data/real/mukca_pivot/campaigns/kuka_14_without_front.yaml, test: [data/real/mukca_pivot/campaigns/kuka_14_front.yaml], candidate: {params: "all,scale"}}
  - {label: all but left_back + scale if selected, train: data/real/mukca_pivot/campaigns/kuka_14_without_left_back.yaml, test: [data/real/mukca_pivot/campaigns/kuka_14_left_back.yaml], candidate: {params: "all,scale"}}
  - {label: all but raised_left + scale if selected, train: data/real/mukca_pivot/campaigns/kuka_14_without_raised_left.yaml, test: [data/real/mukca_pivot/campaigns/kuka_14_raised_left.yaml], candidate: {params: "all,scale"}}
  # in-sample floor: every placement in the fit, judged on each (no held-out figure of this model can
  # be expected below what it reaches on its own training placements)
  - {label: all (in-sample floor), train: data/real/mukca_pivot/campaigns/kuka_14_all.yaml, test: [data/real/mukca_pivot/campaigns/kuka_14_front.yaml, data/real/mukca_pivot/campaigns/kuka_14_left_back.yaml, data/real/mukca_pivot/campaigns/kuka_14_raised_left.yaml]}
  - {label: all + scale (in-sample floor), train: data/real/mukca_pivot/campaigns/kuka_14_all.yaml, test: [data/real/mukca_pivot/campaigns/kuka_14_front.yaml, data/real/mukca_pivot/campaigns/kuka_14_left_back.yaml, data/real/mukca_pivot/campaigns/kuka_14_raised_left.yaml], params: "all,scale"}
published: {value: 0.000347, what: "MUKCa README, Panda test pivot consistency (the iiwa has no published split)"}
