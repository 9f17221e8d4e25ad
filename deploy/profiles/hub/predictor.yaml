# predictor on the home hub: inference stays here, so assistance goes on with the cloud link down.
# It learns from the days it observes (fits in a niced subprocess) and keeps state across restarts.
router: tcp/hub-router:7447
model: lookup                         # the best cheap baseline; a cloud-trained checkpoint can replace it
observe_days: 3
retrain_every_days: 7
state_dir: /var/lib/hearth/predictor
publish_cache: 2000
