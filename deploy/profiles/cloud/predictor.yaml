# predictor in the cloud: the heavy training role. It hears the home's scene graphs and labels over
# the mutual-TLS link (recovering what an outage hid), fits the neural model on them and keeps its
# days and model in state_dir. Its own predictions never enter the home (the hub's access control);
# the hub predictor fetches its checkpoints and, with `inference: cloud`, its per-tick predictions
# (serve_cloud: queryables hearth/<home>/cloud_predictor/{checkpoint,predict}, answered only).
router: tls/cloud-router:7448
model: slatepro
observe_days: 7
retrain_every_days: 1
state_dir: /var/lib/hearth/cloud-predictor
recover: true
serve_cloud: true
