# Beyond the paper (docs/results/beyond_paper.md): the paper's protocol, and beside it the new stack:
# the filtered, re-tapping policy holding the contact depth, on an ensemble of edge_3d models (r, depth
# z, θ) trained on taps at every depth from 0.5 to 6 mm. Rows of `servo` (the paper's training) and
# `filtered` (the ranges' training) side by side in the report's table1_policies.md. The servo rows are
# preset=paper's follows for the same seed: the same collections and trainings under the same step names.
name: beyond
train_taps: 2000
test_taps: 2000
models: [cnn_a, cnn_b]
train:
  recipe: fast
tap_model: cnn_a
slide_model: cnn_b
follow: ["table1_*", "object_*"]
policies: [servo, filtered]       # servo: the paper's models; every other policy: the ranges' models
stack_follow:                     # overrides of every follow of the new stack (a policy other than servo)
  - policy.hold_depth=true        # press each contact towards the trained depth, read from the model's z
  - policy.retap_spread_r_mm=1.0  # these members disagree more than the small models the 0.5 default was set with:
                                  # at 0.5 sliding at r0 = +2 mm re-tapped into the step limit (275 steps, 264 of 330 mm)
stack_slide:                      # overrides of the new stack's sliding follows, after stack_follow
  - motion.drop_mm=4.0            # land and hold 2.5 mm deep (the paper's slides: 1.5 mm, drop_mm=3): at 1.5 mm the
                                  # banana's low stem end reads as ~6 mm off the edge and the slide is lost
ensemble: 2                       # models per kind trained on the ranges (different seeds): their spread drives re-taps
range_task: edge_3d               # the ranges' models also predict the contact depth z
range_with_train: false           # train.h5 keeps 7 frames a tap at one depth, labelled with its depth; the ranges
                                  # keep the one frame at the labelled depth (read), so z is that frame's
range_taps: 6000                  # taps per extra collection
range_collections:                # each: overrides of one extra `touchlab collect`; the ranges' models train on their union
  - "task.ranges.pose_z=[0.5,6.0] tilt_jitter_deg=3 frames_kept=1 keep=read"   # every depth a follow meets
  - "task.ranges.pose_z=[0.5,6.0] tilt_jitter_deg=3 frames_kept=1 keep=read +object.compliance=0.5 taps=3000"
                                  # and a foam object's give: on the rigid taps alone the models read the compliant
                                  # brick's edge ~4 mm off (docs/results/beyond_paper.md)
