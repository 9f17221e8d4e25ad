"""The secured deployment of deploy/new_home.py through real routers on loopback: services log in
with user/password and are held to their contract, the hub-cloud link is mutual TLS with this
deployment's CA only, the cloud hears the home but cannot command the robot."""

import importlib.util
import time
from pathlib import Path

import pytest

from hearth.bus import BusError, ZenohBus, keys
from hearth.msgs import ActivityObservation, Relation, RobotTask, SceneGraph
from hearth.runtime.processes import free_port

REPO = Path(__file__).resolve().parents[2]
HOME = "sec"
pytestmark = pytest.mark.timeout(180)

_spec = importlib.util.spec_from_file_location("hearth_new_home", REPO / "deploy" / "new_home.py")
new_home = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(new_home)


@pytest.fixture(scope="module")
def secrets(tmp_path_factory):
    root = tmp_path_factory.mktemp("secrets")
    new_home.new_home(HOME, root)
    other = tmp_path_factory.mktemp("other_ca")  # another deployment: same names, another CA
    new_home.new_home(HOME, other)
    return root, other


@pytest.fixture
def deployment(secrets, hearth_process, link_proxy):
    root, _ = secrets
    cloud_port, hub_port = free_port(), free_port()
    d = type("D", (), {})()
    d.root, d.cloud_ep, d.hub_ep = root, f"tls/localhost:{cloud_port}", f"tcp/127.0.0.1:{hub_port}"
    cloud = hearth_process(["router", "--config", str(root / "cloud" / "cloud.json5"),
                            "--listen", f"tls/127.0.0.1:{cloud_port}"])
    cloud.wait_for("router ready")
    d.link = link_proxy(cloud_port)
    d.hub = hearth_process(["router", "--config", str(root / HOME / "hub.json5"), "--listen", d.hub_ep,
                            "--connect", d.link.tls_endpoint])
    d.hub.wait_for("router ready")
    return d


def hub_bus(root: Path, d, user: str, **kw) -> ZenohBus:
    return ZenohBus(HOME, user, router=d.hub_ep, config_file=root / HOME / "clients" / f"{user}.json5", **kw)


def cloud_bus(root: Path, d, name: str = "predictor", **kw) -> ZenohBus:
    return ZenohBus(HOME, f"cloud-{name}", router=d.cloud_ep,
                    config_file=root / "cloud" / "clients" / f"{HOME}-{name}.json5", **kw)


def _task(i: int) -> RobotTask:
    return RobotTask(task_id=i, object="cup", destination="table")


def test_contract_traffic_flows_and_forbidden_publishes_are_dropped(deployment, wait_until):
    d, root = deployment, deployment.root
    with hub_bus(root, d, "executor") as executor, hub_bus(root, d, "sim") as sim, \
            hub_bus(root, d, "activity") as activity, cloud_bus(root, d) as cloud:
        tasks, labels = [], []
        sim.subscribe(keys.robot_task(HOME), RobotTask, lambda k, m: tasks.append(m.task_id))
        cloud.subscribe(keys.activity_label(HOME), ActivityObservation, lambda k, m: labels.append(m.tick))
        task_pub = executor.publisher(keys.robot_task(HOME), RobotTask)
        assert task_pub.wait_for_subscribers(15)
        label_pub = activity.publisher(keys.activity_label(HOME), ActivityObservation)
        assert label_pub.wait_for_subscribers(15), "the cloud's subscription never reached the hub"
        task_pub.put(_task(1))
        label_pub.put(ActivityObservation(tick=1, label="breakfast"))
        assert wait_until(lambda: tasks == [1], 10), tasks            # the executor commands the robot
        assert wait_until(lambda: labels == [1], 10), labels             # the cloud hears the routine
        # the same message from anyone else is dropped by the hub router
        activity.publish(keys.robot_task(HOME), _task(2))
        cloud.publish(keys.robot_task(HOME), _task(3))                   # from the cloud: never reaches the robot
        sim.publish(keys.activity_label(HOME), ActivityObservation(tick=99, label="forged"))
        task_pub.put(_task(4))                                           # a later legitimate one still arrives
        assert wait_until(lambda: 4 in tasks, 10)
        time.sleep(0.5)
        assert tasks == [1, 4] and labels == [1], (tasks, labels)


def test_subscribing_outside_the_contract_hears_nothing(deployment, wait_until):
    d, root = deployment, deployment.root
    with hub_bus(root, d, "executor") as executor, hub_bus(root, d, "activity") as activity, \
            hub_bus(root, d, "recorder") as recorder:
        snooped, recorded = [], []
        activity.subscribe(keys.robot_task(HOME), RobotTask, lambda k, m: snooped.append(m.task_id))  # not its contract
        recorder.subscribe(keys.home_all(HOME), RobotTask, lambda k, m: recorded.append(m.task_id))    # the recorder may
        pub = executor.publisher(keys.robot_task(HOME), RobotTask)
        assert pub.wait_for_subscribers(15)
        time.sleep(0.5)
        for i in range(3):
            pub.put(_task(i))
        assert wait_until(lambda: len(recorded) == 3, 10)
        time.sleep(0.5)
        assert snooped == []


def test_wrong_or_missing_password_is_refused(secrets, deployment, tmp_path):
    root, _ = secrets
    good = (root / HOME / "clients" / "executor.json5").read_text()
    wrong = tmp_path / "wrong.json5"
    wrong.write_text(good.replace('"password": "', '"password": "x'))
    nobody = tmp_path / "nobody.json5"
    nobody.write_text('{mode: "client", connect: {timeout_ms: 3000, exit_on_failure: true}}')
    for conf in (wrong, nobody):
        t0 = time.monotonic()
        with pytest.raises(BusError, match="cannot open zenoh session"):
            ZenohBus(HOME, "executor", router=deployment.hub_ep, config_file=conf)
        assert time.monotonic() - t0 < 20
    with ZenohBus(HOME, "executor", router=deployment.hub_ep, config_file=root / HOME / "clients" / "executor.json5"):
        pass  # the right one still gets in


def test_certificate_from_another_ca_is_refused(secrets, deployment, hearth_process, wait_until):
    root, other = secrets
    # a cloud-side service holding a certificate of another CA cannot open a session at all
    with pytest.raises(BusError, match="cannot open zenoh session"):
        ZenohBus(HOME, "intruder", router=deployment.cloud_ep, config_file=other / "cloud" / "clients" / f"{HOME}-predictor.json5")
    # a hub with another CA's certificate never links to the cloud: nothing it says gets there
    rogue_ep = f"tcp/127.0.0.1:{free_port()}"
    rogue = hearth_process(["router", "--config", str(other / HOME / "hub.json5"), "--listen", rogue_ep,
                            "--connect", deployment.cloud_ep])
    rogue.wait_for("router ready")
    with cloud_bus(root, deployment) as cloud, \
            ZenohBus(HOME, "activity", router=rogue_ep, config_file=other / HOME / "clients" / "activity.json5") as fake, \
            hub_bus(root, deployment, "activity") as real:
        heard = []
        cloud.subscribe(keys.activity_label(HOME), ActivityObservation, lambda k, m: heard.append(m.label))
        assert real.publisher(keys.activity_label(HOME), ActivityObservation).wait_for_subscribers(15)
        assert not fake.publisher(keys.activity_label(HOME), ActivityObservation).wait_for_subscribers(4)
        for _ in range(3):
            fake.publish(keys.activity_label(HOME), ActivityObservation(label="rogue"))
        real.publish(keys.activity_label(HOME), ActivityObservation(label="real"))
        assert wait_until(lambda: "real" in heard, 10)
        time.sleep(0.5)
        assert heard == ["real"]


def test_secure_link_cut_and_restored_recovers_the_outage(deployment, wait_until):
    """Recovery (advanced pub/sub on <key>/@adv/...) works through TLS and both routers' access control."""
    d, root = deployment, deployment.root
    with hub_bus(root, d, "activity", cache=100) as hub, cloud_bus(root, d, recover=True) as cloud:
        got = []
        cloud.subscribe(keys.activity_label(HOME), ActivityObservation, lambda k, m: got.append(m.tick))
        pub = hub.publisher(keys.activity_label(HOME), ActivityObservation)
        assert pub.wait_for_subscribers(15)
        for t in range(5):
            pub.put(ActivityObservation(tick=t))
        assert wait_until(lambda: len(got) == 5, 10)
        d.link.cut()
        time.sleep(1.0)
        for t in range(5, 25):
            pub.put(ActivityObservation(tick=t))
        d.link.restore()
        assert wait_until(lambda: len(got) == 25, 30), (got, cloud.stats.missed)
        assert got == list(range(25)) and cloud.stats.missed == 0


def test_black_holed_link_stalls_the_hub_at_most_a_second(deployment, wait_until):
    """A WAN path that goes dead without a reset: TCP backs up into the hub router. Local delivery
    pauses at most ~BLOCK_CLOSE_US (zenoh's default would be 5 s), then goes on without the cloud."""
    d, root = deployment, deployment.root
    graph = SceneGraph(relations=[Relation(object=f"object_{i}", parent="kitchen_counter", confidence=1.0)
                                  for i in range(100)])  # ~3.5 KB, a real scene graph's size
    with hub_bus(root, d, "sim") as sim, hub_bus(root, d, "predictor") as local, cloud_bus(root, d) as cloud:
        arrivals, in_cloud = [], []
        local.subscribe(keys.scene_graph(HOME, "sim"), SceneGraph, lambda k, m: arrivals.append(time.monotonic()))
        cloud.subscribe(keys.scene_graph(HOME, "sim"), SceneGraph, lambda k, m: in_cloud.append(1))
        pub = sim.publisher(keys.scene_graph(HOME, "sim"), SceneGraph)
        assert pub.wait_for_subscribers(15) and wait_until(lambda: _reaches(pub, graph, in_cloud), 15)
        t0, cut = time.monotonic(), False
        while time.monotonic() - t0 < 10.0:  # TCP buffers fill in ~2 s, then the stall would show
            if not cut and time.monotonic() - t0 > 1.0:
                d.link.cut(silent=True)
                cut = True
            pub.put(graph)
            time.sleep(0.0002)
        gaps = [b - a for a, b in zip(arrivals, arrivals[1:])]
        limit = new_home.BLOCK_CLOSE_US / 1e6
        assert max(gaps) < limit + 0.6, f"local delivery stalled {max(gaps):.2f} s"
        assert max(gaps) > 0.5 * limit  # the stall did happen (the link was black-holed, not reset)


def _reaches(pub, graph, in_cloud) -> bool:
    pub.put(graph)
    time.sleep(0.05)
    return bool(in_cloud)


def test_sessions_log_in_again_after_a_hub_router_restart(deployment, hearth_process, wait_until):
    """SIGKILL the secured hub router and start it again: the services' sessions reconnect and
    authenticate by themselves, the access control applies again, the cloud link comes back."""
    d, root = deployment, deployment.root
    with hub_bus(root, d, "executor") as executor, hub_bus(root, d, "sim") as sim, \
            hub_bus(root, d, "activity") as activity, cloud_bus(root, d) as cloud:
        tasks, labels = [], []
        sim.subscribe(keys.robot_task(HOME), RobotTask, lambda k, m: tasks.append(m.task_id))
        cloud.subscribe(keys.activity_label(HOME), ActivityObservation, lambda k, m: labels.append(m.tick))
        task_pub = executor.publisher(keys.robot_task(HOME), RobotTask)
        label_pub = activity.publisher(keys.activity_label(HOME), ActivityObservation)
        assert task_pub.wait_for_subscribers(15) and label_pub.wait_for_subscribers(15)
        d.hub.kill()
        time.sleep(1.0)
        d.hub = hearth_process(["router", "--config", str(root / HOME / "hub.json5"), "--listen", d.hub_ep,
                                "--connect", d.link.tls_endpoint])
        d.hub.wait_for("router ready")

        def flows(i: int) -> bool:
            task_pub.put(_task(i))
            label_pub.put(ActivityObservation(tick=i))
            return wait_until(lambda: i in tasks and i in labels, 0.5)

        assert any(flows(i) for i in range(1, 40)), (tasks, labels)
        activity.publish(keys.robot_task(HOME), _task(999))  # still refused after the restart
        time.sleep(0.5)
        assert 999 not in tasks


def test_the_cloud_answers_only_the_hub_predictor_and_only_on_its_queryables(deployment, wait_until):
    """The link's one way in (deploy/contracts.yaml cloud_link.serves): replies to the hub
    predictor's own queries on hearth/<home>/cloud_predictor/*. Another hub service asking there,
    or the cloud answering on a home queryable (the resident's dialogue), gets nothing through."""
    from hearth.bus import BusTimeout
    from hearth.msgs import Answer, Prediction, PredictionRequest, Question
    from services.predictor.cloud import predict_key

    d, root = deployment, deployment.root
    with cloud_bus(root, d) as cloud, hub_bus(root, d, "predictor") as predictor, \
            hub_bus(root, d, "executor") as executor:
        cloud.serve(predict_key(HOME), PredictionRequest, lambda r: Prediction(model_id="from-cloud"))
        cloud.serve(keys.ask(HOME), Question, lambda q: Answer(answer="from-cloud"))

        def answered() -> bool:
            try:
                return predictor.request(predict_key(HOME), PredictionRequest(), Prediction, timeout=0.5).model_id == \
                    "from-cloud"
            except BusTimeout:
                return False

        assert wait_until(answered, 15)  # the hub predictor gets the cloud's answer
        with pytest.raises(BusTimeout):
            executor.request(predict_key(HOME), PredictionRequest(), Prediction, timeout=1.0)
        with pytest.raises(BusTimeout):
            predictor.request(keys.ask(HOME), Question(), Answer, timeout=1.0)
