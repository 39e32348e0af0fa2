"""The Bus: subscriptions can come and go from any thread while messages flow.

Regression: lcm 1.5.3 frees a subscription that the handler thread is dispatching to when
another thread unsubscribes it (lcm-proj/lcm#619); the executive died of SIGSEGV that way.
The churn runs in a child process so that a crash fails the test instead of pytest.
"""
from __future__ import annotations

import subprocess
import sys
import textwrap
import threading

from lcmtypes import trigger_t

from rosco.bus import Bus
from tests.support import wait_for

# Two floods of messages and four threads subscribing and unsubscribing while handlers run:
# before the fix, 3 of 8 such runs died of SIGSEGV.
CHURN = textwrap.dedent("""
    import threading
    from lcmtypes import trigger_t
    from rosco.bus import Bus

    with Bus("churn") as bus, Bus("flood") as flood:
        stop = threading.Event()

        def publish():
            msg = trigger_t()
            while not stop.is_set():
                flood.publish("churn", msg)

        def churn():
            for _ in range(3000):
                bus.unsubscribe(bus.subscribe("churn", trigger_t, lambda m: sum(range(200))))

        publishers = [threading.Thread(target=publish) for _ in range(2)]
        churners = [threading.Thread(target=churn) for _ in range(4)]
        for t in publishers + churners:
            t.start()
        for t in churners:
            t.join()
        stop.set()
        for t in publishers:
            t.join()
        print("churned", len(bus.subscriptions))
""")


def test_subscribing_and_unsubscribing_from_threads_during_dispatch_does_not_crash():
    done = subprocess.run([sys.executable, "-c", CHURN], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, f"exit {done.returncode}: {done.stderr[-2000:]}"
    assert done.stdout.strip() == "churned 0"


def test_a_handler_can_unsubscribe_itself_and_hears_nothing_more():
    heard: list[trigger_t] = []
    with Bus("self-remover") as bus, Bus("sender") as sender:
        def once(msg: trigger_t) -> None:
            heard.append(msg)
            bus.unsubscribe(sub)

        sub = bus.subscribe("once", trigger_t, once)
        after: list[trigger_t] = []
        bus.subscribe("once", trigger_t, after.append)
        for _ in range(5):
            sender.publish("once", trigger_t())
        assert wait_for(lambda: len(after) == 5, timeout=5.0)
        assert len(heard) == 1 and sub not in bus.subscriptions


def test_unsubscribe_from_another_thread_returns_once_it_took_effect():
    with Bus("remover") as bus, Bus("sender") as sender:
        heard: list[trigger_t] = []
        sub = bus.subscribe("gone", trigger_t, heard.append)
        remover = threading.Thread(target=bus.unsubscribe, args=(sub,))
        remover.start()
        remover.join(timeout=5.0)
        assert not remover.is_alive()
        for _ in range(3):
            sender.publish("gone", trigger_t())
        marker: list[trigger_t] = []
        bus.subscribe("gone-marker", trigger_t, marker.append)
        sender.publish("gone-marker", trigger_t())
        assert wait_for(lambda: marker, timeout=5.0)
        assert heard == []


def test_a_sensor_stream_reaches_only_the_processes_that_listen_on_its_port():
    """joint_states travels on a port of its own: a bus that never subscribed to it does not
    open that port, so the kernel hands it none of those datagrams; the last unsubscribe
    closes the port again."""
    import lcm

    from lcmtypes import joint_state_t
    from rosco.bus import lcm_url
    from rosco.channels import port_offset

    offset = port_offset("joint_states")
    assert offset and port_offset("clock") == 0
    states = joint_state_t()
    states.n, states.name, states.position, states.velocity, states.effort = 1, ["head_pan_joint"], [0.2], [0.0], [0.0]
    everything_on_the_base_port: list[str] = []
    base_port = lcm.LCM(lcm_url())
    base_port.subscribe(".*", lambda channel, _data: everything_on_the_base_port.append(channel))
    with Bus("publisher") as publisher, Bus("listener") as listener, Bus("bystander") as bystander:
        heard: list[joint_state_t] = []
        sub = listener.subscribe("joint_states", joint_state_t, heard.append)
        bystander.subscribe("clock", trigger_t, lambda _msg: None)

        def publish_and_poll() -> bool:
            publisher.publish("joint_states", states)
            publisher.publish("clock_check", states)
            base_port.handle_timeout(20)
            return bool(heard) and "clock_check" in everything_on_the_base_port

        assert wait_for(publish_and_poll, 5)
        assert list(heard[0].position) == [0.2]
        assert "joint_states" not in everything_on_the_base_port
        assert offset in listener._lcs and offset not in bystander._lcs
        listener.unsubscribe(sub)
        assert offset not in listener._lcs



def test_a_process_does_not_hear_what_it_only_publishes():
    """Regression: the dispatcher asked every connection for its fileno, and LCM then opened a
    receive socket on the simulator's publish-only stream ports: it heard all it sent."""
    from urllib.parse import urlsplit

    import psutil

    from lcmtypes import joint_state_t
    from rosco.bus import lcm_url, stream_url
    from rosco.channels import port_offset

    stream_port = urlsplit(stream_url(lcm_url(), port_offset("joint_states"))).port
    states = joint_state_t()
    states.n, states.name, states.position, states.velocity, states.effort = 1, ["head_pan_joint"], [0.2], [0.0], [0.0]

    def sockets_on_stream_port() -> int:
        return sum(1 for c in psutil.Process().net_connections(kind="udp") if c.laddr and c.laddr.port == stream_port)

    with Bus("publisher") as publisher, Bus("listener") as listener:
        publisher.subscribe("process_status", trigger_t, lambda _msg: None)   # it listens on port 0
        heard: list[joint_state_t] = []
        listener.subscribe("joint_states", joint_state_t, heard.append)
        assert wait_for(lambda: publisher.publish("joint_states", states) or bool(heard), 5)
        publisher.subscribe("process_status", trigger_t, lambda _msg: None)   # a few dispatch rounds later
        assert sockets_on_stream_port() == 1, "only the listener's socket is bound to the stream's port"
