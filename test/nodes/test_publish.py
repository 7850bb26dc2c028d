"""publish_loop: a refused lock-step write waits for the reader (reported), never crashes."""

from motor_drive.nodes.common import OK, publish_loop, RCLError, WARN


class FakePublisher:
    """Refuses the first ``refusals`` writes, as Fast DDS does with a full keep-all history."""

    topic_name = '/measurement'

    def __init__(self, refusals: int) -> None:
        self.refusals = refusals
        self.sent = []

    def publish(self, msg) -> None:
        if self.refusals > 0:
            self.refusals -= 1
            raise RCLError('Failed to publish: cannot publish data')
        self.sent.append(msg)


class FakeDiagnostics:
    def __init__(self) -> None:
        self.failed_publishes = self.slow_reader_waits = 0
        self.level, self.message = OK, 'running'
        self.calls = []

    def set(self, level, message, **values) -> None:
        self.level, self.message = level, message
        self.calls.append((level, message, values))


def test_a_refused_write_is_retried_until_the_reader_caught_up():
    pub, diag = FakePublisher(refusals=3), FakeDiagnostics()
    assert publish_loop(pub, 'k=7', diag)
    assert pub.sent == ['k=7'] and diag.failed_publishes == 0 and not diag.calls


def test_lock_step_waits_for_a_slow_reader_and_says_so():
    """
    A recorder starved on a busy machine lost 4 of 11,250 samples of /dq_currents after a
    5 s give-up (fresh-clone CI, both cores busy): lock-step now waits as long as it takes.
    """
    pub, diag = FakePublisher(refusals=20), FakeDiagnostics()      # ~1.4 s of retries
    assert publish_loop(pub, 'k=7', diag, warn_after=0.05)
    assert pub.sent == ['k=7'] and diag.failed_publishes == 0 and diag.slow_reader_waits == 1
    (level, message, values), restored = diag.calls[0], diag.calls[-1]
    assert level == WARN and '/measurement waits for a slow reader' in message
    assert values == {'slow_reader_waits': 1} and restored == (OK, 'running', {})


def test_a_write_refused_beyond_patience_is_reported_not_raised():
    pub, diag = FakePublisher(refusals=10 ** 6), FakeDiagnostics()
    assert not publish_loop(pub, 'k=7', diag, patience=0.02)
    assert pub.sent == [] and diag.failed_publishes == 1
    level, message, values = diag.calls[-1]
    assert level == WARN and '/measurement refused' in message
    assert values == {'failed_publishes': 1}


def test_a_publisher_that_is_shutting_down_is_not_waited_for():
    """Ctrl-C: a write refused because the context shut down ends at once (no 5 s retries)."""
    class ShutDown(FakePublisher):
        def publish(self, msg) -> None:
            raise RCLError("Failed to publish: publisher's context is invalid")
    pub, diag = ShutDown(0), FakeDiagnostics()
    assert not publish_loop(pub, 'k=7', diag, patience=60.0)
    assert diag.failed_publishes == 0 and not diag.calls
