# dialogue on the home hub: puts the predictor's question to the resident (services/dialogue).
# terminal: a person answers at `hearth ask` (its user "terminal" in deploy/contracts.yaml);
# resident: the simulated resident (profile sim).
router: tcp/hub-router:7447
answerer: terminal
