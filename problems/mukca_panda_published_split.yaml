# MUKCa's published Panda figure, on its own split (data/real/mukca_pivot/SOURCE.txt, "published
# split"). MUKCa's README (platonics-delft/kinematics_calibration @b8b4c584) prints, from
# scripts/compute_improved_performance.py --model panda_1: mean absolute error 8.28e-3 -> 1.68e-4 m
# on the train data, 7.79e-3 -> 3.47e-4 m on the test data (means over the placements of each set).
# That script trains on one folder of data/panda_1 and tests on every other folder; at the
# repository's commit ba76a9f7 those were front, side_right and window, byte for byte the shipped
# front, right and back-high (renamed later). The README's training command is
# run_optimizer.py --data panda_1/front: trained on front, judged on side_right (right) and window
# (back-high). The same figure here: test consistency = mean over the two test placements of the
# mean distance of each row's ball centre to its socket's centroid (MUKCa's mean_absolute_error,
# calibrate_fk/utils.py @bc36ad45; its "percentage of removed error" = test_removed_percent).
# The shipped data do not give the published figures (docs/measurements.md, "MUKCa's published
# split"): front's nominal is 10.34 mm, not 8.28, and these test placements cannot give 94.92 %
# removed with a 0.347 mm mean (at least 95.35).
# Run: optcal run problems/mukca_panda_published_split.yaml -o out/mukca_published
name: mukca-panda-published-split
kind: campaign
robot: data/real/mukca_pivot/panda.urdf
chain: panda_link0:ball_link
tool: true
params: all
iterations: 300
fits:
  - {label: front -> side_right (right) + window (back-high), train: data/real/mukca_pivot/campaigns/panda_1_front.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_right.yaml, data/real/mukca_pivot/campaigns/panda_1_back-high.yaml]}
  # MUKCa's regularizer 1e-4 x sum (p - p_nominal)^2 as a prior of 1.3 mm / 1.3 mrad (mukca_panda_pivot.yaml)
  - {label: the same + MUKCa prior, train: data/real/mukca_pivot/campaigns/panda_1_front.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_right.yaml, data/real/mukca_pivot/campaigns/panda_1_back-high.yaml], prior: {length: 0.0013, angle: 0.0013}}
  # the joint scale where the training data select it (optcal.study.campaign_select)
  - {label: the same + scale if selected, train: data/real/mukca_pivot/campaigns/panda_1_front.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_right.yaml, data/real/mukca_pivot/campaigns/panda_1_back-high.yaml], candidate: {params: "all,scale"}}
  # the joint scale forced (not a choice from the training data: for comparison)
  - {label: the same + joint scale, train: data/real/mukca_pivot/campaigns/panda_1_front.yaml, test: [data/real/mukca_pivot/campaigns/panda_1_right.yaml, data/real/mukca_pivot/campaigns/panda_1_back-high.yaml], params: "all,scale"}
published: {value: 0.000347, train: 0.000168, nominal_test: 0.00779, nominal_train: 0.00828, removed_percent_train: 97.97, removed_percent_test: 94.92, what: "MUKCa README @b8b4c584, Panda #1 test pivot consistency (train 0.168 mm): trained on front, tested on side_right and window (here right, back-high)"}
