# executor on the home hub: the only service allowed to send robot tasks (deploy/contracts.yaml).
router: tcp/hub-router:7447
robots: [robot]
