"""The harness spring law as a MuJoCo ``mjcb_passive`` callback, native and pure Python.

A joint carries a harness cubic spring when its user data starts with `SPRING_TAG`::

    jnt_user[j] = [SPRING_TAG, k, k * Lambda, z_offset]

and then gets the passive force ``-(k Z + k Lambda Z**3)`` with ``Z = qpos + z_offset`` on its
dof. Only scalar joints (slide, hinge) are served; models without the tag (``nuser_jnt < 4``
or the tag absent) are left untouched, so a callback left installed cannot corrupt them.

A slide joint carries a whole chain of two cubic springs in series, with a massless junction
eliminated (`harness.solvers.mujoco.eliminated`), when its user data starts with `CHAIN_TAG`::

    jnt_user[j] = [CHAIN_TAG, k1, k1 Lambda1, k2, k2 Lambda2, z_offset, slot]

Its dof gets ``-F``, the force both springs carry once the junction balances them at the chain's
total elongation ``Z = qpos + z_offset`` (`chain_split`). ``slot`` >= 0 names two entries of
``mjData.userdata``: the last solve's Z1, which warm-starts the next one, and its Newton
iteration count; -1 (or ``nuserdata`` too small) starts every solve from the linear split.
The model then needs ``nuser_jnt >= CHAIN_USER_SIZE``.

A scalar joint carries a polynomial spring of degree d (SI coefficients b_j, b_0 = 0) when its
user data starts with `POLYNOMIAL_TAG`::

    jnt_user[j] = [POLYNOMIAL_TAG, z_offset, d, b_1, ..., b_d]

and gets ``-(b_1 Z + ... + b_d Z**d)`` (Horner); the model needs ``nuser_jnt >= 3 + d``. A user
law, a Python function f that numba compiles (`register_function` gives it a process-wide id),
starts with `FUNCTION_TAG`::

    jnt_user[j] = [FUNCTION_TAG, k * unit, unit, z_offset, law_id]

and gets ``-(k unit f(Z / unit))``. A native callback serves the user laws it was compiled for
(`native_passive`, one cfunc per set of laws, cached); a law it was not compiled for gets a NaN
force, so its run diverges at once instead of running without the spring.

The native version is a numba ``cfunc``; it reads ``mjModel``/``mjData`` through raw
pointers, at byte offsets found once per process by scanning probe models for values the
Python bindings also expose (`struct_offsets`).

MuJoCo has one global ``mjcb_passive``. `native_callback` and `python_callback` are
reference-counted context managers around it: the first user installs, the last one out
restores whatever was there before. Order of use::

    model = spec.compile()        # 1. compile first: compilation runs the pipeline, and a
                                  #    callback installed then would see a half-built model
    with native_callback():       # 2. then install (native_callback(laws_of([model])) for user laws)
        data = mujoco.MjData(model)
        mujoco.mj_step(model, data)
"""

from __future__ import annotations

import collections
import contextlib
import ctypes
import dataclasses
import enum
import math
import threading
from collections.abc import Callable, Iterable, Iterator

import mujoco
import numpy as np

SPRING_TAG = 7.0203e7
"""First ``jnt_user`` entry of a harness spring: a value no hand-written user data has by chance."""

USER_SIZE = 4
"""``jnt_user`` entries a harness spring needs: tag, k, k*Lambda, z_offset."""

CHAIN_TAG = 7.0203e7 + 2.0
"""First ``jnt_user`` entry of a two-spring chain whose junction the callback eliminates."""

CHAIN_USER_SIZE = 7
"""``jnt_user`` entries a chain needs: tag, k1, k1*Lambda1, k2, k2*Lambda2, z_offset, slot."""

CHAIN_USERDATA_SIZE = 2
"""``mjData.userdata`` entries a chain's slot holds: the last Z1 and its iteration count."""

POLYNOMIAL_TAG = 7.0203e7 + 4.0
"""First ``jnt_user`` entry of a polynomial spring: tag, z_offset, degree d, b_1 ... b_d (SI)."""

FUNCTION_TAG = 7.0203e7 + 6.0
"""First ``jnt_user`` entry of a user law: tag, k * unit, unit, z_offset, law id."""

FUNCTION_USER_SIZE = 5
"""``jnt_user`` entries a user law needs."""


def polynomial_user(coefficients: Iterable[float], offset: float) -> list[float]:
    """The ``jnt_user`` row of a polynomial spring: force -(sum_j b_j Z^j), b = (b_1, ..., b_d), SI."""
    b = [float(value) for value in coefficients]
    if not b:
        raise ValueError("a polynomial spring needs at least b_1")
    return [POLYNOMIAL_TAG, float(offset), float(len(b)), *b]


def function_user(law_id: int, k: float, unit: float, offset: float) -> list[float]:
    """The ``jnt_user`` row of user law ``law_id`` (`register_function`): force -(k unit f(Z / unit))."""
    return [FUNCTION_TAG, k * unit, unit, float(offset), float(law_id)]


#: Newton iterations after which `chain_split` stops; bisection alone would close the bracket
#: [0, Z] to an ulp within about 1100 halvings from any start. Measured on the presets
#: (tests/test_eliminated.py), counting the last iteration that finds the step below an ulp: at
#: most 4 from the linear split, at most 4 warm-started (mean 3.0 to 3.9: RK4's stages move x
#: between calls, so the last solve is not much closer than the linear split).
CHAIN_MAX_ITERATIONS = 200

_SCALAR_JOINTS = (int(mujoco.mjtJoint.mjJNT_SLIDE), int(mujoco.mjtJoint.mjJNT_HINGE))


@dataclasses.dataclass(frozen=True)
class CallbackKind:
    """Which harness callback holds MuJoCo's hook: the Python one, or the native one compiled for
    these user laws (ids of `register_function`; empty for the built-in laws only)."""

    native: bool
    laws: frozenset[int] = frozenset()

    @property
    def value(self) -> str:
        if not self.native:
            return "the Python passive callback"
        if not self.laws:
            return "the native passive callback"
        return f"the native passive callback with user laws {', '.join(law_name(i) for i in sorted(self.laws))}"

    def serves(self, other: CallbackKind) -> bool:
        """True when a run that needs ``other`` can share this callback: a native callback serves
        every set of user laws it was compiled for, and any subset of it."""
        return self == other or (self.native and other.native and other.laws <= self.laws)


PYTHON = CallbackKind(native=False)


@dataclasses.dataclass(frozen=True)
class StructOffsets:
    """Byte offsets of the fields the native callback reads.

    ``nuser_jnt``, ``njnt`` and ``nuserdata`` are ``mjtSize`` (int64); the others are pointers.
    """

    nuser_jnt: int
    njnt: int
    nuserdata: int
    jnt_type: int
    jnt_qposadr: int
    jnt_dofadr: int
    jnt_user: int
    qpos: int
    qfrc_passive: int
    userdata: int


def _words(address: int, nwords: int) -> np.ndarray:
    return np.ctypeslib.as_array((ctypes.c_int64 * nwords).from_address(address))


def _pointer_offset(address: int, value: int, limit_words: int) -> int:
    """Byte offset of the struct field holding the array pointer ``value``.

    Other fields can hold the same address, always earlier in the struct: empty arrays point
    where the next array starts, and mjData.buffer (followed by arena) equals mjData.qpos. The
    field is therefore the last match within a few words of the first one; the pointer block
    runs on for hundreds of fields past the ones read here, so the window stays inside it.
    Reads in growing chunks and stops at the first match, never far past the field.
    """
    start, chunk = 0, 256
    while start < limit_words:
        stop = min(start + chunk, limit_words)
        hits = np.flatnonzero(_words(address + 8 * start, stop - start) == value)
        if hits.size:
            first = start + int(hits[0])
            window = _words(address + 8 * first, _ALIAS_WINDOW)
            return 8 * (first + int(np.flatnonzero(window == value)[-1]))
        start, chunk = stop, 2 * chunk
    raise RuntimeError(f"pointer {value:#x} not found in the first {8 * limit_words} bytes of the struct")


def _probe(nbodies: int, nuser: int, nuserdata: int) -> tuple[mujoco.MjModel, mujoco.MjData]:
    # A chain of ball-jointed bodies: njnt, nq = 4 njnt, nv = 3 njnt, nbody and ngeom all differ,
    # so a count field is not confused with its neighbours.
    body = "<body><joint type='ball'/><geom size='.1'/><geom size='.1'/>{}</body>"
    tree = "{}"
    for _ in range(nbodies):
        tree = tree.format(body)
    size = f"<size nuser_jnt='{nuser}' nuserdata='{nuserdata}'/>"
    xml = f"<mujoco>{size}<worldbody>{tree.format('')}</worldbody></mujoco>"
    model = mujoco.MjModel.from_xml_string(xml)
    return model, mujoco.MjData(model)


# The sizes block opens mjModel; mjModel is a few kB; mjData holds ~160 kB of solver statistics before its pointers.
_COUNT_WORDS = 512
_MODEL_WORDS = 1 << 13
_DATA_WORDS = 1 << 16
# Words after a pointer's first match searched for a later alias of it.
_ALIAS_WINDOW = 16


def _locate() -> StructOffsets:
    probes = [_probe(3, 7, 29), _probe(5, 11, 37)]
    offsets: dict[str, int] = {}
    for name in ("njnt", "nuser_jnt", "nuserdata"):
        # A count can coincide with another count in one probe; the two probes disagree on all
        # but the right offset.
        common = set(range(0, 8 * _COUNT_WORDS, 8))
        for model, _ in probes:
            words = _words(model._address, _COUNT_WORDS)
            common &= set((8 * np.flatnonzero(words == getattr(model, name))).tolist())
        if len(common) != 1:
            raise RuntimeError(f"mjModel.{name}: expected one offset, found {sorted(common)}")
        offsets[name] = common.pop()
    model, data = probes[0]
    for name in ("jnt_type", "jnt_qposadr", "jnt_dofadr", "jnt_user"):
        offsets[name] = _pointer_offset(model._address, getattr(model, name).ctypes.data, _MODEL_WORDS)
    for name in ("qpos", "qfrc_passive", "userdata"):
        offsets[name] = _pointer_offset(data._address, getattr(data, name).ctypes.data, _DATA_WORDS)
    result = StructOffsets(**offsets)
    for model, data in probes:
        _verify(result, model, data)
    return result


def _verify(offsets: StructOffsets, model: mujoco.MjModel, data: mujoco.MjData) -> None:
    def word(address: int, offset: int) -> int:
        return int(_words(address + offset, 1)[0])

    expected_model = {
        "nuser_jnt": model.nuser_jnt,
        "njnt": model.njnt,
        "nuserdata": model.nuserdata,
        "jnt_type": model.jnt_type.ctypes.data,
        "jnt_qposadr": model.jnt_qposadr.ctypes.data,
        "jnt_dofadr": model.jnt_dofadr.ctypes.data,
        "jnt_user": model.jnt_user.ctypes.data,
    }
    expected_data = {
        "qpos": data.qpos.ctypes.data,
        "qfrc_passive": data.qfrc_passive.ctypes.data,
        "userdata": data.userdata.ctypes.data,
    }
    for name, value in expected_model.items():
        if word(model._address, getattr(offsets, name)) != value:
            raise RuntimeError(f"mjModel.{name} offset {getattr(offsets, name)} does not verify")
    for name, value in expected_data.items():
        if word(data._address, getattr(offsets, name)) != value:
            raise RuntimeError(f"mjData.{name} offset {getattr(offsets, name)} does not verify")


_offsets: StructOffsets | None = None
#: The compiled native callbacks, one per set of user laws (frozenset of ids); never freed, so a
#: pointer MuJoCo holds always stays valid.
_natives: dict[frozenset[int], object] = {}
_build_lock = threading.Lock()


@dataclasses.dataclass(frozen=True)
class _UserLaw:
    function: Callable[[float], float]
    compiled: Callable[[float], float]


#: Every user law registered in this process, by id (ids start at 1; 0 is never a law).
_user_laws: dict[int, _UserLaw] = {}
_law_ids: dict[Callable[[float], float], int] = {}


def register_function(function: Callable[[float], float], compiled: Callable[[float], float] | None = None) -> int:
    """The id under which the callbacks evaluate the user law ``function`` (one float in and out).

    The same function (by identity) always gets the same id. ``compiled`` is its numba
    dispatcher (nopython), compiled here from ``function`` when not given; the native callback
    calls it, the Python callback calls ``function``.
    """
    with _build_lock:
        if function in _law_ids:
            return _law_ids[function]
    if compiled is None:
        from numba import njit

        compiled = njit(function)
    with _build_lock:
        law_id = _law_ids.setdefault(function, len(_law_ids) + 1)
        _user_laws.setdefault(law_id, _UserLaw(function, compiled))
        return law_id


def law_name(law_id: int) -> str:
    """``module:function`` of a registered user law (or ``#id`` if unknown)."""
    law = _user_laws.get(law_id)
    if law is None:
        return f"#{law_id}"
    return f"{getattr(law.function, '__module__', '?')}:{getattr(law.function, '__qualname__', '?')}"


def laws_of(models: Iterable[mujoco.MjModel]) -> frozenset[int]:
    """The user laws (ids) the joints of ``models`` carry: what their native callback must serve."""
    laws: set[int] = set()
    for model in models:
        if model.nuser_jnt < FUNCTION_USER_SIZE:
            continue
        rows = model.jnt_user[model.jnt_user[:, 0] == FUNCTION_TAG]
        laws.update(int(value) for value in rows[:, 4])
    return frozenset(laws)


def struct_offsets() -> StructOffsets:
    """The verified byte offsets, found on first call."""
    global _offsets
    with _build_lock:
        if _offsets is None:
            _offsets = _locate()
        return _offsets


def chain_split(total: float, k1: float, cubic1: float, k2: float, cubic2: float, start: float) -> tuple[float, int]:
    """(Z1, iterations): where the junction of two cubic springs in series balances them.

    Solves g(Z1) = f1(Z1) - f2(Z - Z1) = 0, f_i(z) = k_i z + cubic_i z^3 (SI: cubic_i = k_i
    Lambda_i >= 0), for the total elongation Z. g is strictly increasing (g' = f1' + f2' > 0)
    and changes sign on [0, Z] (both springs stretch the same way), so Newton from ``start``
    (the last solve's Z1; the linear split Z k2 / (k1 + k2) when ``start`` is outside [0, Z]
    or NaN) is kept inside a bracket that shrinks every step, bisecting where Newton would
    leave it. It stops when g is 0, Newton's step is below a few ulp of Z1 or the bracket has
    closed to a few ulp: Z1 is then as exact as floats allow, and so is the common force f1(Z1).

    Plain Python, compiled by numba into the native callback and called as is by the Python one.
    """
    lo, hi = min(0.0, total), max(0.0, total)
    z1 = start
    if not lo <= z1 <= hi:
        z1 = total * k2 / (k1 + k2)
    ulps = 4.0 * 2.220446049250313e-16
    for iteration in range(1, CHAIN_MAX_ITERATIONS + 1):
        z2 = total - z1
        g = (k1 + cubic1 * z1 * z1) * z1 - (k2 + cubic2 * z2 * z2) * z2
        if g == 0.0:
            return z1, iteration
        if g > 0.0:
            hi = z1
        else:
            lo = z1
        step = g / (k1 + 3.0 * cubic1 * z1 * z1 + k2 + 3.0 * cubic2 * z2 * z2)
        if abs(step) <= ulps * abs(z1) or hi - lo <= ulps * max(abs(lo), abs(hi)):
            return z1, iteration
        z1 = z1 - step
        if not lo < z1 < hi:
            z1 = 0.5 * (lo + hi)
    return z1, CHAIN_MAX_ITERATIONS + 1


def _law_dispatch(laws: Iterable[int]):
    """An njit function ``evaluate(law_id, z)`` calling the compiled user law ``law_id``, NaN for
    any other id: one comparison per law, chained through closures (each law a compile-time
    constant of its link)."""
    from numba import njit

    @njit
    def unknown(law, z):
        return math.nan

    evaluate = unknown
    for law_id in sorted(laws):
        evaluate = _dispatch_link(float(law_id), _user_laws[law_id].compiled, evaluate)
    return evaluate


def _dispatch_link(law_id: float, function, rest):
    from numba import njit

    @njit
    def evaluate(law, z):
        if law == law_id:
            return function(z)
        return rest(law, z)

    return evaluate


def _compile(offsets: StructOffsets, laws: frozenset[int] = frozenset()):
    from llvmlite import ir
    from numba import cfunc, njit, types
    from numba.extending import intrinsic

    @intrinsic
    def load_int64(typingctx, base, offset):
        def codegen(context, builder, signature, args):
            address = builder.gep(args[0], [args[1]])
            return builder.load(builder.bitcast(address, ir.IntType(64).as_pointer()))

        return types.int64(types.voidptr, types.intp), codegen

    def pointer_loader(element):
        @intrinsic
        def load_pointer(typingctx, base, offset):
            result = types.CPointer(element)

            def codegen(context, builder, signature, args):
                address = builder.gep(args[0], [args[1]])
                pointer_type = context.get_value_type(result)
                return builder.load(builder.bitcast(address, pointer_type.as_pointer()))

            return result(types.voidptr, types.intp), codegen

        return load_pointer

    load_doubles = pointer_loader(types.float64)
    load_ints = pointer_loader(types.int32)
    nuser_at, njnt_at, user_at, type_at = offsets.nuser_jnt, offsets.njnt, offsets.jnt_user, offsets.jnt_type
    qposadr_at, dofadr_at, qpos_at, qfrc_at = offsets.jnt_qposadr, offsets.jnt_dofadr, offsets.qpos, offsets.qfrc_passive
    nuserdata_at, userdata_at = offsets.nuserdata, offsets.userdata
    tag, slide, hinge = SPRING_TAG, _SCALAR_JOINTS[0], _SCALAR_JOINTS[1]
    chain_tag, chain_size, slot_size = CHAIN_TAG, CHAIN_USER_SIZE, CHAIN_USERDATA_SIZE
    polynomial_tag, function_tag, function_size = POLYNOMIAL_TAG, FUNCTION_TAG, FUNCTION_USER_SIZE
    split = njit(chain_split)
    evaluate = _law_dispatch(laws)

    # Offsets are compile-time constants of this closure; no on-disk cache, so a different
    # MuJoCo build can never run code compiled for another layout.
    @cfunc(types.void(types.voidptr, types.voidptr), nopython=True)
    def passive(m, d):
        nuser = load_int64(m, nuser_at)
        if nuser < 4:
            return
        njnt = load_int64(m, njnt_at)
        user = load_doubles(m, user_at)
        jtype = load_ints(m, type_at)
        qposadr = load_ints(m, qposadr_at)
        dofadr = load_ints(m, dofadr_at)
        qpos = load_doubles(d, qpos_at)
        qfrc = load_doubles(d, qfrc_at)
        for j in range(njnt):
            u = j * nuser
            if user[u] == tag and (jtype[j] == slide or jtype[j] == hinge):
                z = qpos[qposadr[j]] + user[u + 3]
                qfrc[dofadr[j]] -= user[u + 1] * z + user[u + 2] * (z * z * z)
            elif user[u] == chain_tag and nuser >= chain_size and jtype[j] == slide:
                slot = int(user[u + 6])
                warm = slot >= 0 and slot + slot_size <= load_int64(m, nuserdata_at)
                userdata = load_doubles(d, userdata_at)
                start = userdata[slot] if warm else math.nan
                z1, iterations = split(qpos[qposadr[j]] + user[u + 5], user[u + 1], user[u + 2], user[u + 3], user[u + 4], start)
                qfrc[dofadr[j]] -= (user[u + 1] + user[u + 2] * z1 * z1) * z1
                if warm:
                    userdata[slot] = z1
                    userdata[slot + 1] = iterations
            elif user[u] == polynomial_tag and (jtype[j] == slide or jtype[j] == hinge):
                degree = int(user[u + 2])
                if 1 <= degree and 3 + degree <= nuser:
                    z = qpos[qposadr[j]] + user[u + 1]
                    force = user[u + 2 + degree]
                    for i in range(degree - 1, 0, -1):
                        force = force * z + user[u + 2 + i]
                    qfrc[dofadr[j]] -= force * z
            elif user[u] == function_tag and nuser >= function_size and (jtype[j] == slide or jtype[j] == hinge):
                z = (qpos[qposadr[j]] + user[u + 3]) / user[u + 2]
                qfrc[dofadr[j]] -= user[u + 1] * evaluate(user[u + 4], z)

    return passive


def native_passive(laws: Iterable[int] = ()):
    """The callback compiled for the user laws ``laws`` (ids; a numba ``CFunc``, cached per set);
    install its ``.ctypes``, never the object. Without laws: the built-in laws only."""
    key = frozenset(int(law) for law in laws)
    unknown = sorted(key - set(_user_laws))
    if unknown:
        raise ValueError(f"user laws {unknown} are not registered (register_function)")
    offsets = struct_offsets()
    with _build_lock:
        if key not in _natives:
            _natives[key] = _compile(offsets, key)
        return _natives[key]


def python_passive(m: mujoco.MjModel, d: mujoco.MjData) -> None:
    """The same laws as the native callback, in Python through the bindings (benchmark only)."""
    if m.nuser_jnt < USER_SIZE:
        return
    for j in range(m.njnt):
        user = m.jnt_user[j]
        if user[0] != SPRING_TAG or m.jnt_type[j] not in _SCALAR_JOINTS:
            continue
        z = d.qpos[m.jnt_qposadr[j]] + user[3]
        d.qfrc_passive[m.jnt_dofadr[j]] -= user[1] * z + user[2] * z**3
    _python_laws(m, d)
    if m.nuser_jnt < CHAIN_USER_SIZE:
        return
    for j in range(m.njnt):
        user = m.jnt_user[j]
        if user[0] != CHAIN_TAG or m.jnt_type[j] != _SCALAR_JOINTS[0]:
            continue
        slot = int(user[6])
        warm = 0 <= slot and slot + CHAIN_USERDATA_SIZE <= m.nuserdata
        start = float(d.userdata[slot]) if warm else math.nan
        total = float(d.qpos[m.jnt_qposadr[j]] + user[5])
        z1, iterations = chain_split(total, *(float(value) for value in user[1:5]), start)
        d.qfrc_passive[m.jnt_dofadr[j]] -= (user[1] + user[2] * z1 * z1) * z1
        if warm:
            d.userdata[slot : slot + 2] = (z1, iterations)


def _python_laws(m: mujoco.MjModel, d: mujoco.MjData) -> None:
    """The polynomial and user-law rows of `python_passive`."""
    for j in range(m.njnt):
        user = m.jnt_user[j]
        if m.jnt_type[j] not in _SCALAR_JOINTS:
            continue
        if user[0] == POLYNOMIAL_TAG and 1 <= int(user[2]) and 3 + int(user[2]) <= m.nuser_jnt:
            degree = int(user[2])
            z = d.qpos[m.jnt_qposadr[j]] + user[1]
            force = user[2 + degree]
            for i in range(degree - 1, 0, -1):
                force = force * z + user[2 + i]
            d.qfrc_passive[m.jnt_dofadr[j]] -= force * z
        elif user[0] == FUNCTION_TAG and m.nuser_jnt >= FUNCTION_USER_SIZE:
            law = _user_laws.get(int(user[4]))
            z = (d.qpos[m.jnt_qposadr[j]] + user[3]) / user[2]
            d.qfrc_passive[m.jnt_dofadr[j]] -= user[1] * (math.nan if law is None else law.function(float(z)))


class _GlobalHook:
    """One of MuJoCo's process-global hooks, held by reference count.

    The first holder installs its target, later holders share it when its kind serves theirs
    (``kind.serves(other)``: the same kind, or a native callback compiled for more user laws),
    and the last one out restores whatever was there before; any other holder is refused while
    it is held. The lock makes this safe across threads: no run ever sees the hook vanish.
    """

    def __init__(self, get, set_) -> None:
        self.get, self.set = get, set_
        self.lock = threading.Lock()
        self.count = 0
        self.kind = None
        self.previous = None

    @contextlib.contextmanager
    def hold(self, target, kind) -> Iterator[None]:
        with self.lock:
            if self.count and not self.kind.serves(kind):
                raise RuntimeError(f"{self.kind.value} is installed; cannot install {kind.value}")
            if self.count == 0:
                self.previous = self.get()
                self.set(target)
                self.kind = kind
            self.count += 1
        try:
            yield
        finally:
            with self.lock:
                self.count -= 1
                if self.count == 0:
                    self.set(self.previous)
                    self.kind, self.previous = None, None


_passive = _GlobalHook(mujoco.get_mjcb_passive, mujoco.set_mjcb_passive)


def native_callback(laws: Iterable[int] = ()) -> contextlib.AbstractContextManager[None]:
    """Hold the native harness callback installed for the ``with`` block (compile models first).

    ``laws``: the user laws (ids, `laws_of`) the models stepped inside need. A callback already
    held serves the block if it was compiled for all of them; one compiled for other laws is
    held by another run, and this raises `RuntimeError` (one passive hook per process).
    """
    laws = frozenset(int(law) for law in laws)
    # Build before taking the lock: the first numba compilation takes a second or so.
    return _passive.hold(native_passive(laws).ctypes, CallbackKind(native=True, laws=laws))


def python_callback() -> contextlib.AbstractContextManager[None]:
    """Hold the pure-Python harness callback installed for the ``with`` block (benchmark only)."""
    return _passive.hold(python_passive, PYTHON)


def installed_callback_count() -> int:
    """How many ``with`` blocks currently hold a harness callback (0: none installed by us)."""
    with _passive.lock:
        return _passive.count


class _WarningCapture(enum.Enum):
    CAPTURE = "the harness warning capture"

    def serves(self, other: _WarningCapture) -> bool:
        return self is other


#: MuJoCo's default warning handler appends to MUJOCO_LOG.TXT in the working directory, so a
#: diverging run would leave a file behind; while a run steps, warnings go here instead (runs
#: detect divergence from MjData's warning counters, not from these messages).
_messages: collections.deque[str] = collections.deque(maxlen=16)
_warning_hook = _GlobalHook(mujoco.get_mju_user_warning, mujoco.set_mju_user_warning)


def captured_warnings() -> contextlib.AbstractContextManager[None]:
    """Route MuJoCo's warnings to `recent_warnings` for the ``with`` block (reference-counted)."""
    return _warning_hook.hold(_messages.append, _WarningCapture.CAPTURE)


def recent_warnings() -> tuple[str, ...]:
    """The last MuJoCo warnings seen while `captured_warnings` was held."""
    return tuple(_messages)
