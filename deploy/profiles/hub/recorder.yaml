# recorder on the home hub: every message of the home to MCAP (services/recorder/README.md).
router: tcp/hub-router:7447
out_dir: /var/lib/hearth/recordings
