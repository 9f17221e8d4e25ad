"""A second process for tests/integration: serves hearth/<home>/echo/predict and republishes each
Clock it hears on hearth/<home>/echo/clock with tick + 1000. Runs until SIGTERM."""

import signal
import sys
import threading

from hearth.bus import ZenohBus, keys
from hearth.msgs import Clock, Prediction, PredictionRequest


def main(router: str, home: str) -> int:
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    with ZenohBus(home, "echo", router=router) as bus:
        out = bus.publisher(keys.topic(home, "echo", "clock"), Clock)
        bus.subscribe(keys.clock(home), Clock, lambda k, m: out.put(Clock(tick=m.tick + 1000)))
        bus.serve(keys.topic(home, "echo", "predict"), PredictionRequest,
                  lambda req: Prediction(model_id=f"echo:{len(req.windows)}", tick=sum(req.windows)))
        bus.liveliness_token(keys.alive(home, "echo"))
        print("echo ready", flush=True)
        stop.wait(120)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
