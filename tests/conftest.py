"""Shared pytest fixtures."""

import os
import sys
import tempfile
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent
WS_PACKAGES = (
    "tde_description",
    "tde_core",
    "tde_msgs_bridge",
    "tde_sim_node",
    "tde_controller_node",
    "tde_analysis",
    "tde_viz",
    "tde_bringup",
)


@pytest.fixture(scope="session")
def repo_root():
    """Absolute path of the repository root."""
    return REPO_ROOT


def _prepend(paths, current):
    """Join ``paths`` (existing ones only) before the entries of ``current``, without duplicates."""
    entries = [str(p) for p in paths if Path(p).exists()]
    entries += [c for c in (current or "").split(os.pathsep) if c]
    return os.pathsep.join(dict.fromkeys(entries))


DEFAULT_BASE_DOMAIN = 37  # the Makefile's ROS_DOMAIN_ID
DOMAINS = 233  # Fast DDS's domains, 0..232 (tde_msgs_bridge.ros_env.MAX_DOMAIN_ID)
DOMAIN_LOCKS = Path(tempfile.gettempdir()) / "tde-test-domains"  # shared by the sessions of this host


def base_domain() -> int:
    """The domain the tests' own domains are counted from: ROS_DOMAIN_ID of the environment
    (`make test ROS_DOMAIN_ID=42`), 37 when unset."""
    return int(os.environ.get("ROS_DOMAIN_ID", DEFAULT_BASE_DOMAIN))


class DomainPool:
    """The session's ROS domains, each handed out once: (base + k) mod 233 for k = 1, 2, ..., 232;
    the base itself is left to what runs outside the tests' own domains (a tool the test process
    runs with its own environment, a node started by hand).

    While a test runs, its domain is held with an exclusive flock on ``lock_dir/<domain>.lock``; a
    domain another session of this host holds (a second `make test` on the same base) is passed
    over and tried again at the next request, so two sessions never share a domain at one time.
    A session that needs more than 232 domains fails, saying how many it used, instead of
    handing a domain out twice. ``lock_dir`` None: no locks (this session's bookkeeping only)."""

    def __init__(self, base: int, lock_dir=None):
        self.base, self.lock_dir = int(base), lock_dir
        self.used = []  # in the order handed out
        self.passed_over = []  # held by another session when their turn came
        self.k = 0  # the last offset tried
        self.locks = {}  # domain -> its open lock file

    def take(self) -> int:
        for domain in list(self.passed_over):
            if self._lock(domain):
                self.passed_over.remove(domain)
                return self._use(domain)
        while self.k < DOMAINS - 1:
            self.k += 1
            domain = (self.base + self.k) % DOMAINS
            if self._lock(domain):
                return self._use(domain)
            self.passed_over.append(domain)
        held = (
            f"; {len(self.passed_over)} more are held by other test sessions on this host" if self.passed_over else ""
        )
        pytest.fail(
            f"no ROS domain left for this test: the session has used {len(self.used)} of the {DOMAINS - 1} "
            f"domains ROS_DOMAIN_ID {self.base} + 1 .. + {DOMAINS - 1} (mod {DOMAINS}){held}; "
            "a domain is never handed to two tests",
            pytrace=False,
        )

    def release(self, domain: int) -> None:
        """The test of `domain` has ended: another session may take it (this one never again)."""
        lock = self.locks.pop(domain, None)
        if lock is not None:
            lock.close()

    def _use(self, domain: int) -> int:
        self.used.append(domain)
        return domain

    def _lock(self, domain: int) -> bool:
        if self.lock_dir is None:
            return True
        import fcntl

        try:
            Path(self.lock_dir).mkdir(parents=True, exist_ok=True)
            lock = open(Path(self.lock_dir) / f"{domain}.lock", "w")
        except OSError:  # no lock to be had here: this session's own bookkeeping still holds
            return True
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock.close()
            return False
        self.locks[domain] = lock
        return True


def ros_environment(domain: int) -> dict:
    """An environment for running ROS executables on `domain`: localhost-only discovery;
    AMENT_PREFIX_PATH lists the colcon workspace's package prefixes, then the venv (whose
    share/ament_index holds the ROS wheels' packages); PYTHONPATH has what ``install/setup.sh``
    would add: ros2_ws/build/<pkg> (where --symlink-install puts the egg-info the installed
    entry-point scripts look up) and install/<pkg>/lib/pythonX.Y/site-packages."""
    install = REPO_ROOT / "ros2_ws" / "install"
    build = REPO_ROOT / "ros2_ws" / "build"
    site = Path("lib") / f"python{sys.version_info[0]}.{sys.version_info[1]}" / "site-packages"
    prefixes = [install / p for p in WS_PACKAGES] + [Path(sys.prefix)]
    pythonpath = [build / p for p in WS_PACKAGES] + [install / p / site for p in WS_PACKAGES]
    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["ROS_DOMAIN_ID"] = str(domain)
    env["AMENT_PREFIX_PATH"] = _prepend(prefixes, env.get("AMENT_PREFIX_PATH"))
    env["PYTHONPATH"] = _prepend(pythonpath, env.get("PYTHONPATH"))
    return env


def pytest_configure(config):
    from tde_msgs_bridge.ros_env import domain_id_problem

    problem = domain_id_problem(os.environ)
    if problem:
        raise pytest.UsageError(problem)
    config.addinivalue_line("markers", "graph: starts ROS processes (DDS, a domain of its own) or mounts a disk")
    config.addinivalue_line("markers", "unit: in this process, no ROS graph")
    config.addinivalue_line(
        "markers", "parallel_safe: a graph test that `make test` runs beside others (PARALLEL_SAFE)"
    )


# a test that takes one of these (or a fixture that does) starts processes
GRAPH_FIXTURES = {"ros_env", "module_ros_env", "realtime_task_ntsm_run", "tmpfs_disk"}


# Graph tests that may run beside another test (`make test`'s first pass, on both cores): each
# starts processes that refuse their settings and exit, checks what nodes say of their settings,
# of a full disk or of their memory, or runs a lock-step graph whose every number is checked
# against the in-process loop's, which a loaded CPU slows but cannot change. None of them times
# anything, runs in real time or needs a quiet machine.
PARALLEL_SAFE = {
    "test_unknown_variant_exits_non_zero_listing_valid_ones",
    "test_invalid_startup_parameter_exits_with_reason",
    "test_malformed_parameters_file_exits_2_with_the_reason",
    "test_graph_cli_rejects_a_latency_bound_below_minus_one",
    "test_graph_refuses_a_malformed_parameters_file",
    "test_lockstep_run_matches_in_process_loop",
    "test_an_arm_parameter_that_does_not_fit_is_refused_by_name",
    "test_a_lockstep_panda_run_has_exact_counts_and_the_in_process_numbers",
    "test_tde_graph_robot_ur5e_from_the_command_line",
    "test_simulator_rejects_each_invalid_parameter",
    "test_existing_out_is_refused",
    "test_bad_recorder_parameters_are_refused_before_a_bag_exists",
    "test_container_rejects_bad_component_lists",
    "test_a_bad_parameter_of_one_node_stops_the_container_with_its_reason",
    "test_bad_settings_are_refused_by_name",
    "test_each_reference_is_reached_and_tracked",
    "test_wall_clock_stamps_are_tracked_as_the_run_time",
    "test_a_start_off_the_circle_is_approached_within_the_limits",
    "test_without_the_approach_the_same_start_spikes_into_the_limits",
    "test_composed_lockstep_run_matches_in_process_loop",
    "test_the_bag_holds_the_markers_and_decodes_with_foxglove_libraries",
    "test_the_foxglove_layout_shows_only_what_the_bag_holds",
    "test_the_plotjuggler_layout_shows_only_what_the_bag_holds",
    "test_the_animation_draws_the_arm_whose_tip_is_the_recorded_x",
    "test_the_report_holds_the_animation_of_the_afntsm_run",
    "test_every_parameter_is_described_ranged_and_fixed_unless_a_gain",
    "test_types_and_qos_are_taken_from_the_publishers_by_one_rule",
    "test_graph_takes_a_parameters_file_and_ros_args_for_every_process",
    "test_runtime_gain_change_is_validated",
    "test_parameter_file_loads_and_command_line_wins",
    "test_installed_controller_reports_its_variant",
    "test_estimate_reading_says_the_constant_estimate_is_not_used",
    "test_each_node_takes_its_own_section_of_the_params_file",
    "test_the_recorder_composes_with_the_other_two",
    "test_a_recorder_whose_neighbour_fails_to_start_closes_its_bag",
    "test_a_composed_graph_in_a_namespace_takes_its_settings",
    "test_robot_and_variant_cannot_change_before_configure",
    "test_simulator_without_controller_gives_up_with_a_reason",
    "test_too_many_joint_names_are_rejected_and_memory_stays_bounded",
    "test_a_second_publisher_the_simulator_reports_is_a_fault_of_the_controller",
    "test_a_node_whose_log_folder_is_full_says_so_and_runs_on",
    "test_tde_graph_refuses_a_run_whose_log_folder_is_full",
    "test_tde_graph_warns_when_the_log_disk_fills_during_the_run",
    "test_a_drain_that_times_out_closes_the_bag_and_exits_1",
    "test_sigint_again_while_stopping_leaves_the_exit_code",
    "test_a_destructor_stuck_in_finalization_does_not_keep_a_node_from_exiting",
    "test_sigterm_ends_a_teardown_stuck_with_the_gil",
    "test_a_teardown_stuck_with_the_gil_is_ended_by_the_backstop_with_its_exit_code_and_stacks",
    "test_a_composed_recorder_closes_its_bag_before_a_neighbour_teardown_hangs",
    "test_markers_that_cannot_be_drawn_are_said_in_the_log",
    "test_an_exit_code_set_while_closing_results_is_the_one_the_backstop_exits_with",
    "test_an_exception_in_a_node_fails_the_process_and_is_printed_even_if_the_teardown_hangs",
}


def pytest_collection_modifyitems(config, items):
    """Mark each test `graph` or `unit` by what it uses, so `-m unit` is the quick loop and
    `make test` runs both; and `parallel_safe` the graph tests of PARALLEL_SAFE."""
    for item in items:
        uses_graph = GRAPH_FIXTURES & set(getattr(item, "fixturenames", ()))
        item.add_marker(pytest.mark.graph if uses_graph else pytest.mark.unit)
        if uses_graph and getattr(item, "originalname", item.name) in PARALLEL_SAFE:
            item.add_marker(pytest.mark.parallel_safe)


@pytest.fixture(scope="session")
def ros_domains():
    """The session's DomainPool, counted from ROS_DOMAIN_ID; its locks under DOMAIN_LOCKS
    (TDE_TEST_DOMAIN_LOCKS names another folder: tests/test_network.py runs a session of its own)."""
    return DomainPool(base_domain(), Path(os.environ.get("TDE_TEST_DOMAIN_LOCKS", DOMAIN_LOCKS)))


class RosEnv:
    """What the `ros_env` fixture hands a test: ``ros_env()`` is an environment (a new dict each
    call, for the caller to change) on the test's own domain, ``ros_env.domain``, which no other
    test of the session gets; ``ros_env.other()`` one on a further domain of its own, for a second
    graph that must not hear the first."""

    def __init__(self, pool: DomainPool):
        self.pool = pool
        self.domains = [pool.take()]

    @property
    def domain(self) -> int:
        return self.domains[0]

    def __call__(self) -> dict:
        return ros_environment(self.domain)

    def other(self) -> dict:
        self.domains.append(self.pool.take())
        return ros_environment(self.domains[-1])

    def release(self) -> None:
        for domain in self.domains:
            self.pool.release(domain)


@pytest.fixture
def ros_env(ros_domains):
    """A RosEnv: environments on domains of this test's own (see there)."""
    envs = RosEnv(ros_domains)
    yield envs
    envs.release()


@pytest.fixture(scope="module")
def module_ros_env(ros_domains):
    """A RosEnv held for a whole module: for a module-scoped fixture that runs one graph which
    several of the module's tests then only read (its domain is no test's own but the fixture's)."""
    envs = RosEnv(ros_domains)
    yield envs
    envs.release()


@pytest.fixture(scope="session")
def realtime_task_ntsm_run(ros_domains, tmp_path_factory):
    """(bag, run_graph's result) of one real-time graph run, task_ntsm, case nominal, 3 s, made on a
    domain of its own when a test first asks for it; the tests that take it (in test_graph and
    test_score_replay) only read its bag, whatever the run's share of answered states."""
    from tde_bringup.graph import run_graph

    envs = RosEnv(ros_domains)
    bag = tmp_path_factory.mktemp("realtime_task_ntsm") / "bag"
    try:
        res = run_graph("task_ntsm", "nominal", 3.0, bag, realtime=True, env=envs(), timeout=120)
    finally:
        envs.release()
    return bag, res


@pytest.fixture
def controller_counts(ros_env, tmp_path):
    """Return ``counts() -> dict``: the counters of the last /diagnostics report of the controller on
    the test's domain (ros_helpers.ControllerCounts), from a listener that runs from before the test
    starts the controller; call it once the controller has stopped."""
    from ros_helpers import ControllerCounts

    listener = ControllerCounts(ros_env(), tmp_path / "controller_counts.log")
    yield listener
    listener.close()


SHM = Path("/dev/shm")


def _orphaned_fastdds_segments(since: float):
    """Fast DDS shared-memory segments made since `since` whose owner is gone. An owner holds an
    exclusive flock on the segment's `_el` file while it lives; tests that SIGKILL a node leave the
    segment behind, and Fast DDS does not remove it (`fastdds shm clean` does, but the PyPI wheels
    lack that tool). Port files (`fastrtps_port*`) are shared and left alone."""
    import fcntl

    for el in SHM.glob("fastrtps_*_el"):
        segment = el.with_name(el.name[:-3])
        if segment.name.startswith("fastrtps_port"):
            continue
        try:
            if el.stat().st_mtime < since:
                continue
            fd = os.open(el, os.O_RDONLY)
        except OSError:
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            continue  # its owner is alive
        else:
            yield segment, el
        finally:
            os.close(fd)


def _remove(segments) -> None:
    for segment, el in list(segments):
        for path in (segment, el):
            try:
                path.unlink()
            except OSError:
                pass


@pytest.fixture(scope="session", autouse=True)
def remove_orphaned_fastdds_segments():
    """Before the session, remove every segment whose owner is gone (a session that was itself
    killed leaves them; a new participant on the same port could then read a dead one's last
    announcement from it and see a ghost publisher until its lease ends, which the ownership
    checks take for a second publisher); after it, what the session's killed nodes left."""
    import time

    _remove(_orphaned_fastdds_segments(0.0))
    start = time.time() - 1.0
    yield
    _remove(_orphaned_fastdds_segments(start))


@pytest.fixture
def tmpfs_disk(tmp_path):
    """Return ``make(size, fill=False) -> Path``: a tmpfs of `size` (mount's syntax: 64m) under
    tmp_path, filled to the last byte when `fill`; unmounted after the test. Needs root: the test
    is skipped where a tmpfs cannot be mounted."""
    import subprocess

    mounted = []

    def make(size, fill=False):
        disk = tmp_path / f"disk{len(mounted)}"
        disk.mkdir()
        r = subprocess.run(
            ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(disk)], capture_output=True, text=True
        )
        if r.returncode != 0:
            pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip()}")
        mounted.append(disk)
        if fill:
            with open(disk / "filler", "wb") as f:
                try:
                    while True:
                        f.write(bytes(1 << 16))
                        f.flush()
                except OSError:
                    pass
        return disk

    yield make
    for disk in mounted:
        subprocess.run(["umount", "-l", str(disk)], check=False)
