# activity on the home hub (docker-compose.yml, profile hub). Fields: services/activity/README.md.
# household: the default ../shared/homer_plus/householdA (mounted in compose); set it for a real home.
router: tcp/hub-router:7447
clock_source: sim
publish_cache: 2000                   # ~2 weeks of labels kept for the cloud to recover after an outage
