"""Shared fixtures of the peer tests: a Rust process under test and a Python Cyclone DDS peer,
both inside one private, loopback-only network namespace.

Run (from the repository root, as root):

    python3 -m venv target/peer-venv
    target/peer-venv/bin/pip install -r tests/peers/requirements.txt
    cargo build --example ros_plumbing_demo
    mkdir -p target/peer-js && cp tests/peers/js/package*.json target/peer-js/ &&
        (cd target/peer-js && npm ci --ignore-scripts)     # for test_foxglove_js.py
    tests/peers/netns.sh target/peer-venv/bin/python -m pytest tests/peers -v

The whole pytest session runs inside the namespace made by netns.sh; each test gets its own
ROS_DOMAIN_ID so leftovers of one test cannot be discovered by the next. The session refuses to
start outside a private namespace (any interface besides lo visible, or the host's netns).
"""

import itertools
import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]


def visible_interfaces():
    """Interfaces of this process's network namespace (/proc/net/dev is per namespace,
    unlike /sys/class/net, which shows the namespace that mounted sysfs)."""
    lines = Path("/proc/net/dev").read_text().splitlines()[2:]
    return sorted(line.split(":", 1)[0].strip() for line in lines)


def in_private_loopback_namespace():
    """True only if this process sees no interface but lo (so no DDS packet can reach eth0)
    and its network namespace differs from the host's, as recorded by netns.sh (PID 1's
    namespace is not readable in every container)."""
    interfaces = visible_interfaces()
    if interfaces != ["lo"]:
        return False, f"interfaces other than lo are visible: {interfaces}"
    own = os.stat("/proc/self/ns/net").st_ino
    host = os.environ.get("GEARBOX_HOST_NETNS_INO")
    if host is None:
        try:
            host = os.stat("/proc/1/ns/net").st_ino
        except OSError:
            return False, "host network namespace unknown (GEARBOX_HOST_NETNS_INO unset)"
    if int(host) == own:
        return False, "running in the host's network namespace"
    return True, "ok"


def pytest_configure(config):
    ok, why = in_private_loopback_namespace()
    if not ok:
        pytest.exit(
            f"refusing to run DDS peer tests outside a private loopback-only network namespace: "
            f"{why}. Run through tests/peers/netns.sh.",
            returncode=3,
        )


# Every binary the peer tests run comes from one optimised build (tests/run_all.sh makes it in
# one cargo invocation, so the features are unified and nothing is compiled twice).
BUILD_COMMAND = "cargo build --release -p gearbox_sim -p gearbox_sim_ros --bins --examples"


def built(relative, override_env=None):
    """target/release/RELATIVE (the environment variable OVERRIDE_ENV, when set, replaces it);
    fails the test naming the build command when it is missing."""
    default = REPO_ROOT / "target" / "release" / relative
    path = Path(os.environ.get(override_env, default)) if override_env else default
    if not path.exists():
        pytest.fail(f"{path} missing: run `{BUILD_COMMAND}` first")
    return path



def build_compiled_peer(peer_dir, what, needs, timeout_s):
    """Runs PEER_DIR/build.sh (it skips the build when no source changed); fails the test
    naming WHAT and the packages it NEEDS (tests/run_all.sh installs them) when it fails."""
    build = subprocess.run(
        ["bash", str(peer_dir / "build.sh")], capture_output=True, text=True, timeout=timeout_s
    )
    if build.returncode != 0:
        pytest.fail(
            f"building {what} failed (needs {needs}; tests/run_all.sh installs them):\n"
            f"{build.stdout}\n{build.stderr}"
        )


def generate_dataset(root, spec_text):
    """Runs `gearbox_sim dataset` (release build) on SPEC_TEXT under ROOT; returns its --out."""
    spec = root / "spec.yaml"
    spec.write_text(spec_text)
    out = root / "out"
    result = subprocess.run([str(built("gearbox_sim", "GEARBOX_SIM_BIN")), "dataset", "--spec",
                             str(spec), "--out", str(out), "--jobs", "2"],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return out

_domain_ids = itertools.count(11)


@pytest.fixture
def domain_id():
    """A DDS domain id of this test alone."""
    return next(_domain_ids)


def rust_env(domain_id, **extra):
    env = dict(os.environ)
    env.update(
        {
            "RUST_LOG": "warn,rustdds=error",
            "ROS_DISTRO": "jazzy",
            "ROS_DOMAIN_ID": str(domain_id),
        }
    )
    env.update({k: str(v) for k, v in extra.items()})
    return env


@pytest.fixture(scope="session")
def demo_binary():
    """The example under test; GEARBOX_DEMO_BIN overrides the release build's path."""
    return built("examples/ros_plumbing_demo", "GEARBOX_DEMO_BIN")


class Spawned(subprocess.Popen):
    """A child process whose stderr is read while it runs, by a thread of its own.

    An unread stderr pipe fills at 64 KiB and the child's next log line then blocks in
    write(2) while holding its logger's lock; with RustDDS that stalls every thread that
    logs, discovery's among them (a secured peer beside an unsecured Cyclone DDS participant
    logs an error line per protected-domain violation and stopped mid-handshake for as long
    as the test did not read it). stdout stays a plain pipe: the peers print one result line.
    `communicate()` returns (stdout, all of stderr); `stderr_text()` the stderr so far (all of
    it once the process has exited)."""

    def __init__(self, argv, env):
        super().__init__([str(a) for a in argv], env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
        self._stderr_pipe, self.stderr = self.stderr, None
        self._stderr_lines = []
        self._stderr_reader = threading.Thread(target=self._read_stderr, daemon=True)
        self._stderr_reader.start()

    def _read_stderr(self):
        for line in self._stderr_pipe:
            self._stderr_lines.append(line)
        self._stderr_pipe.close()

    def communicate(self, input=None, timeout=None):
        out, _ = super().communicate(input, timeout)
        return out, self.stderr_text()

    def stderr_text(self):
        if self.poll() is not None:
            # (A grandchild could hold the pipe open: do not wait for it forever.)
            self._stderr_reader.join(timeout=10.0)
        return "".join(self._stderr_lines)


@pytest.fixture
def spawn():
    """Starts processes (argv, env) and kills those still running at the end of the test."""
    procs = []

    def start(argv, env):
        proc = Spawned(argv, env)
        procs.append(proc)
        return proc

    yield start
    for proc in procs:
        if proc.poll() is None:
            proc.kill()
        proc.communicate(timeout=5)


def wait_until(predicate, timeout_s, poll_s=0.02):
    """Polls predicate until it returns a truthy value or the timeout passes."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(poll_s)
    return predicate()


def stop_with(proc, sig, timeout_s):
    """Sends sig and returns (exit code, seconds until exit), or (None, timeout) if it hangs."""
    sent = time.monotonic()
    proc.send_signal(sig)
    try:
        code = proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return None, timeout_s
    return code, time.monotonic() - sent


__all__ = ["wait_until", "stop_with", "rust_env", "signal"]
