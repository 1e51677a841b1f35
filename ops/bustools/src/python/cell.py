# Joining a cell and listening in: what shared/bus/src/bus.rs (`Bus::open`, `Bus::onlooker`) does,
# from Python. This part of throwcell_bus.py is written by hand (ops/bustools/src/python/cell.py).

# Longest single wait on a topic's wake-up event, s: Ctrl-C is noticed within it.
SLEEP_SLICE = 0.05


class NoCell(Exception):
    """No cell to join: a bad cell name, or a run directory that names none."""


def check_cell_name(name):
    """Raises NoCell unless `name` is 1 to MAX_CELL_NAME_LEN bytes of A-Z a-z 0-9 -."""
    if not 0 < len(name.encode()) <= MAX_CELL_NAME_LEN:
        raise NoCell(f"cell name {name!r}: 1 to {MAX_CELL_NAME_LEN} bytes")
    if not all(c.isascii() and (c.isalnum() or c == "-") for c in name):
        raise NoCell(f"cell name {name!r}: only A-Z a-z 0-9 and -")


def runs_root():
    """Where runs go unless told otherwise: $THROWCELL_RUNS, else runs/ here."""
    return os.environ.get("THROWCELL_RUNS") or "runs"


def newest_run(root):
    """The most recently modified run directory (one holding logs/) under `root`, or None."""
    try:
        entries = [os.path.join(root, e) for e in os.listdir(root)]
    except OSError:
        return None
    runs = [(os.path.getmtime(p), p) for p in entries if os.path.isdir(os.path.join(p, "logs"))]
    return max(runs)[1] if runs else None


def cell_name(cell_or_run_dir=None):
    """The cell to join: a run directory's (its file `cell`), a cell's name as given, or, for
    None, the newest run's under runs_root()."""
    where = os.fspath(cell_or_run_dir) if cell_or_run_dir is not None else newest_run(runs_root())
    if where is None:
        raise NoCell(f"no run under {runs_root()} names a cell: pass a cell name or a run directory")
    if os.path.isdir(where):
        try:
            with open(os.path.join(where, "cell"), encoding="utf-8") as f:
                name = f.read().strip()
        except OSError:
            name = ""
        if not name:
            raise NoCell(f"{where} does not name its cell: pass the cell's name")
        where = name
    check_cell_name(where)
    return where


def cell_config(cell):
    """iceoryx2's configuration of cell `cell`, as `config_for` in shared/bus/src/bus.rs builds
    it: the file prefix tc_<cell>_, cleanup of dead nodes, few expired connections."""
    check_cell_name(cell)
    config = iox.config.default()
    config.global_cfg.prefix = iox.FileName.new(f"tc_{cell}_")
    config.global_cfg.node.cleanup_dead_nodes_on_creation = True
    config.global_cfg.node.cleanup_dead_nodes_on_destruction = True
    config.global_cfg.service.cleanup_dead_nodes_on_open = True
    config.defaults.publish_subscribe.subscriber_expired_connection_buffer = EXPIRED_CONNECTIONS
    return config


def cell_files(cell, config):
    """Every file of cell `cell` in shared memory and iceoryx2's directory (`cell_files` in
    shared/bus/src/cleanup.rs)."""
    prefix = f"tc_{cell}_"
    files = []
    for top in ("/dev/shm", config.global_cfg.root_path.to_string()):
        for where, dirs, names in os.walk(top):
            rel = os.path.relpath(where, top)
            if (0 if rel == "." else rel.count(os.sep) + 1) >= 3:
                dirs.clear()  # as deep as the Rust side looks
            files.extend(os.path.join(where, n) for n in names if n.startswith(prefix))
    return files


def restrict_to_owner(cell, config):
    """Takes group and other access away from every file of the cell, as `Bus::open` does
    (iceoryx2 makes its node counter readable and writable by every user)."""
    for path in cell_files(cell, config):
        try:
            mode = os.stat(path).st_mode & 0o777
            if mode & 0o077:
                os.chmod(path, mode & 0o700)
        except FileNotFoundError:
            pass


def topic_of(topic):
    """The Topic of a topic name ("arm/state") or of a structure (ArmState)."""
    name = topic if isinstance(topic, str) else getattr(topic, "TOPIC", None)
    if name not in TOPICS:
        raise KeyError(f"unknown topic {topic!r}; the topics are: {', '.join(TOPICS)}")
    return TOPICS[name]


class Onlooker:
    """A subscriber on one topic that the cell never waits for: on a lossless topic a full
    onlooker misses samples instead of holding the publisher. It hands on every sample as it
    came (copies, unchecked)."""

    def __init__(self, node, topic, block=True):
        self.topic = topic
        t = topic
        self._service = (
            node.service_builder(iox.ServiceName.new(t.name))
            .publish_subscribe(t.type)
            .enable_safe_overflow(not t.lossless)
            .subscriber_max_buffer_size(t.buffer)
            .history_size(t.history)
            .subscriber_max_borrowed_samples(HELD_SAMPLES)
            .max_publishers(t.max_publishers)
            .max_subscribers(MAX_SUBSCRIBERS)
            .max_nodes(MAX_NODES)
            .open_or_create()
        )
        self._port = self._service.subscriber_builder().name(iox.PortName.new(ONLOOKER)).create()
        self._listener = None
        if block:
            event = (
                node.service_builder(iox.ServiceName.new(f"{t.name}/event"))
                .event()
                .max_notifiers(t.max_publishers)
                .max_listeners(MAX_SUBSCRIBERS)
                .max_nodes(MAX_NODES)
                .notifier_created_event(iox.EventId.new(NOTIFIER_CREATED))
                .open_or_create()
            )
            self._listener = event.listener_builder().create()

    def try_recv(self):
        """The oldest sample not yet received (a copy of its structure), or None."""
        sample = self._port.receive()
        if sample is None:
            return None
        copy = self.topic.type()
        ctypes.memmove(ctypes.byref(copy), sample.payload_ptr, ctypes.sizeof(copy))
        sample.delete()
        return copy

    def recv(self, timeout=None):
        """The oldest sample not yet received, waiting up to `timeout` s (None: forever); None
        when none came in time. Sleeps on the topic's wake-up event, or polls every ms when
        opened with block=False."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            sample = self.try_recv()
            if sample is not None:
                return sample
            left = SLEEP_SLICE if deadline is None else min(SLEEP_SLICE, deadline - time.monotonic())
            if left <= 0:
                return None
            if self._listener is not None:
                self._listener.timed_wait(iox.Duration.from_secs_f64(left))
            else:
                time.sleep(min(left, 0.001))

    def __iter__(self):
        """Every sample as it comes, forever."""
        while True:
            yield self.recv()

    def publishers(self):
        """Publishers the topic has now."""
        return self._service.dynamic_config.number_of_publishers()

    def close(self):
        """Gives the ports back at once (they also go when the object does)."""
        for port in (self._port, self._listener):
            if port is not None:
                port.delete()
        self._port = self._listener = self._service = None


class Cell:
    """This process's node on the bus of one cell (see open_cell)."""

    def __init__(self, cell, node_name="python"):
        self.name = cell
        config = cell_config(cell)
        builder = iox.NodeBuilder.new().name(iox.NodeName.new(node_name)).config(config)
        # Python keeps its own Ctrl-C (KeyboardInterrupt); iceoryx2 installs no handler.
        builder = builder.signal_handling_mode(iox.SignalHandlingMode.Disabled)
        self._node = builder.create(iox.ServiceType.Ipc)
        restrict_to_owner(cell, config)
        self._onlookers = []

    def onlooker(self, topic, block=True):
        """An Onlooker on `topic`, a topic name ("throw/outcome") or its structure (ThrowOutcome)."""
        onlooker = Onlooker(self._node, topic_of(topic), block)
        self._onlookers.append(onlooker)
        return onlooker

    def close(self):
        """Closes every onlooker, then leaves the bus."""
        for onlooker in self._onlookers:
            onlooker.close()
        self._onlookers = []
        self._node = None  # the node leaves the bus when the last reference to it goes

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def open_cell(cell_or_run_dir=None, node_name="python"):
    """Joins the bus of a cell as node `node_name`: the cell of a run directory, a cell named, or
    (None) the newest run's; see cell_name. Raises NoCell when there is none to join."""
    return Cell(cell_name(cell_or_run_dir), node_name)


def as_dict(sample):
    """A structure's fields as Python values: nested structures as dicts, arrays as lists, codes
    of wire enums as their names (an unknown code stays a number)."""
    out = {}
    for name, _ in sample._fields_:
        value = getattr(sample, name)
        codes = sample.CODES.get(name)
        if codes is not None:
            out[name] = codes(value).name if value in codes._value2member_map_ else value
        else:
            out[name] = _plain(value)
    return out


def _plain(value):
    if isinstance(value, ctypes.Structure):
        return as_dict(value)
    if isinstance(value, ctypes.Array):
        return [_plain(v) for v in value]
    return value
