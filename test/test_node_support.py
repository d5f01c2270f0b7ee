"""Log throttling per reason, and guarded callbacks."""
from nao_com_ik_ros.nodes.node_support import LogThrottle, call_guarded


class Clock:
    t = 0.0

    def __call__(self):
        return self.t


def test_throttle_is_per_key():
    clock = Clock()
    throttle = LogThrottle(1.0, clock)
    assert throttle.ready("a") and throttle.ready("b")
    assert not throttle.ready("a") and not throttle.ready("a")
    assert throttle.take_suppressed("a") == 2 and throttle.take_suppressed("a") == 0
    clock.t = 1.5
    assert throttle.ready("a")


def test_call_guarded_logs_instead_of_raising():
    lines = []

    class Logger:
        def error(self, message):
            lines.append(message)

    throttle = LogThrottle(1.0, Clock())

    def boom():
        raise RuntimeError("kaput")

    for _ in range(3):
        call_guarded(Logger(), throttle, "tick", boom)
    assert lines == ["tick: unexpected RuntimeError: kaput"]
    seen = []
    call_guarded(Logger(), throttle, "cb", seen.append, 1)
    assert seen == [1]
