# predictor on the home hub: inference stays here, so assistance goes on with the cloud link down.
# It learns from the days it observes (fits in a niced subprocess) and keeps state across restarts.
# Every 10 minutes it asks the cloud predictor for a newer model (fitted there on the same days),
# checks it and swaps it in; the last one is kept in state_dir. Score check off: the hub's recent
# days are the cloud's training days, where its own count table always looks best.
router: tcp/hub-router:7447
model: lookup                         # the best cheap baseline, until a cloud-trained checkpoint replaces it
observe_days: 3
retrain_every_days: 7
state_dir: /var/lib/hearth/predictor
publish_cache: 2000
checkpoint_poll_s: 600
checkpoint_gate_days: 0
# inference: cloud                    # ask the cloud each tick (HEARTH_PREDICTOR_INFERENCE=cloud); the hub
# cloud_timeout_s: 0.25               # predicts itself whenever no answer comes in time
inference: local
