"""The verdict of one exercise check, and the spread helpers the checks share.

A check returns a ``Verdict``; the notebook's check cell prints it and ends with
``verdict.points``, which nbgrader reads as the cell's (partial) grade.
"""

from __future__ import annotations

import contextlib
import contextvars
import math
import types
from dataclasses import dataclass

import numpy as np

__all__ = [
    "NOT_DONE",
    "Verdict",
    "block_means",
    "borrowed",
    "compare_within_spread",
    "finite_array",
    "finite_number",
    "float_arrays",
    "not_done",
    "own_code_verdict",
    "predicted_and_measured",
    "prediction_changed",
    "prediction_verdict",
    "standard_error",
    "student_call",
    "student_number",
]

NOT_DONE = "not done yet"  # how every check's message starts while the answer is missing


@dataclass(frozen=True)
class Verdict:
    """A check's outcome: ``passed``, a short ``message`` (a hint when wrong), ``points`` earned."""

    passed: bool
    message: str
    max_points: float = 1.0
    done: bool = True  # False: the answer is still None or the stub untouched
    earned: float = 0.0  # when not passed: the points of the parts that are right (``predicted_and_measured``)
    prediction_points: float = 0.0  # > 0: the verdict judged a prediction worth this much (``predicted_and_measured``)

    @property
    def points(self) -> float:
        """``max_points`` if passed, else the parts' ``earned`` (what nbgrader reads from the check cell)."""
        return float(self.max_points) if self.passed else float(self.earned)

    def __str__(self) -> str:
        return self.message


def not_done(what: str, max_points: float) -> Verdict:
    """The verdict of an exercise whose answer is still missing: no points, no error."""
    return Verdict(False, f"{NOT_DONE}: {what}", max_points, done=False)


def prediction_verdict(prediction, choices, what: str, max_points: float) -> Verdict | None:
    """The verdict on a prediction that is missing (``not done yet``: "predict <what>: one of ...")
    or not one of ``choices``; None when it is one of them and the check goes on."""
    if prediction is None:
        return not_done(f"predict {what}: one of {list(choices)}", max_points)
    if prediction not in choices:
        return Verdict(False, f"{prediction!r}: the prediction must be one of {list(choices)}", max_points)
    return None


def own_code_verdict(
    fn, name: str, references, yourself: str, max_points: float, write: str | None = None
) -> Verdict | None:
    """The verdict on a build-it-yourself function ``fn`` that is missing ("not done yet: write
    <write>", ``write`` being ``name`` unless given) or is or calls one of the library's
    ``references`` ("not quite: <name> uses the library's ...; <yourself>"); None when it is the
    student's own and the check goes on."""
    if fn is None:
        return not_done(f"write {name if write is None else write}", max_points)
    if (used := borrowed(fn, references)) is not None:
        return Verdict(False, f"not quite: {name} uses the library's {used}; {yourself}", max_points)
    return None


def student_call(fn, args: tuple, name: str, returns: str, max_points: float) -> tuple[object, Verdict | None]:
    """``fn(*args)``, a student's function, as (its result, None); or (None, the verdict) where it
    raises ("not quite: <name> raised ...") or returns None ("not done yet: <name> returns None:
    <returns>"). A student's bug is a verdict, not a crash of the check cell."""
    try:
        result = fn(*args)
    except Exception as err:
        return None, Verdict(False, f"not quite: {name} raised {type(err).__name__}: {err}", max_points)
    if result is None:
        return None, not_done(f"{name} returns None: {returns}", max_points)
    return result, None


def student_number(value, name: str, must_be: str, max_points: float) -> tuple[float | None, Verdict | None]:
    """A student's answer ``value`` as (a float, None); or (None, the verdict "not quite: <name>
    must be <must_be>, got ...") where it is not a number."""
    try:
        return float(value), None
    except (TypeError, ValueError):
        return None, Verdict(False, f"not quite: {name} must be {must_be}, got {value!r}", max_points)


# the first recorded prediction's hash while a check runs on a prediction that differs from it
_CHANGED: contextvars.ContextVar[str | None] = contextvars.ContextVar("changed_prediction", default=None)


@contextlib.contextmanager
def prediction_changed(first: str | None):
    """While in this block, ``predicted_and_measured`` gives the prediction no points and says that
    it differs from the first one checked (``first``: that one's hash); None: judged as it is."""
    token = _CHANGED.set(first)
    try:
        yield
    finally:
        _CHANGED.reset(token)


def predicted_and_measured(
    measured: Verdict,
    predicted_right: bool,
    outcome: str,
    hint: str,
    detail: str = "",
    prediction_points: float | None = None,
) -> Verdict:
    """An exercise that scores a prediction and a measurement apart, half its points each
    (``prediction_points`` for the prediction, the rest for the measurement, when given).

    ``measured``: the verdict on the measurement alone (its figures are said only when the
    prediction is right too; a hint when it is wrong, never the prediction's outcome);
    ``predicted_right``: whether the prediction is what the check finds; ``outcome``: that finding
    in words, said only when the prediction is right (a wrong one cannot be corrected from the
    verdict); ``hint``: said when it is wrong; ``detail``: the check's own figures, said only when
    both parts are right. Inside ``prediction_changed(first)`` the prediction earns nothing and the
    verdict says neither whether it is right nor the outcome.
    """
    guess = measured.max_points / 2 if prediction_points is None else float(prediction_points)
    if not 0 < guess < measured.max_points:
        raise ValueError(f"prediction_points = {guess:g}; allowed: (0, {measured.max_points:g}), the exercise's points")
    run = measured.max_points - guess

    def points(n: float) -> str:
        return f"{n:g} point" + ("" if n == 1 else "s")

    what = measured.message.removeprefix("correct: ").removeprefix("not quite: ")
    first = _CHANGED.get()
    if measured.passed and predicted_right and first is None:
        said = f"correct: {what}; {outcome}" + (f" ({detail})" if detail else "")
        return Verdict(True, said, measured.max_points, prediction_points=guess)
    said = [f"your measurement is right ({points(run)})" if measured.passed else what]
    if first is not None:
        predicted_right = False
        said.append(
            f"your prediction changed after its first check (recorded as {first[:12]}): it earns 0 of {points(guess)}"
        )
    elif predicted_right:
        said.append(f"your prediction is right ({points(guess)}): {outcome}")
    else:
        said.append(f"your prediction is not what the check finds (0 of {points(guess)}). Hint: {hint}")
    earned = run * measured.passed + guess * predicted_right
    message = f"not quite ({earned:g} of {measured.max_points:g} points): " + "; ".join(said)
    return Verdict(False, message, measured.max_points, earned=earned, prediction_points=guess)


def borrowed(fn, references) -> str | None:
    """The name of the library's reference among ``references`` (functions, classes) that a
    student's build-it-yourself ``fn`` is or calls, or None: ``fn`` itself, a name its code (and
    the functions and lambdas inside it) reads, or a global or closure variable bound to one."""
    names = {getattr(r, "__name__", ""): r for r in references}
    if any(fn is r for r in references) or (getattr(fn, "__module__", None) or "").startswith("lettersim."):
        return getattr(fn, "__name__", repr(fn))
    bound = [c.cell_contents for c in getattr(fn, "__closure__", None) or () if _filled(c)]
    stack = [fn.__code__] if isinstance(getattr(fn, "__code__", None), types.CodeType) else []
    env = getattr(fn, "__globals__", {})
    while stack:
        code = stack.pop()
        for name in code.co_names:
            if name in names or any(env.get(name) is r for r in references):
                return name if name in names else f"{name} ({getattr(env[name], '__name__', name)})"
        stack += [c for c in code.co_consts if isinstance(c, types.CodeType)]
    return next((getattr(b, "__name__", "") for b in bound if any(b is r for r in references)), None)


def _filled(cell) -> bool:
    try:
        cell.cell_contents  # noqa: B018  (an empty cell raises)
    except ValueError:
        return False
    return True


def block_means(values: np.ndarray, n_blocks: int = 5) -> np.ndarray:
    """Split ``values`` (T,) into ``n_blocks`` consecutive blocks; return each block's mean."""
    return np.array([b.mean() for b in np.array_split(np.asarray(values, dtype=float), n_blocks)])


def standard_error(values) -> np.ndarray | float:
    """The standard error of the mean over axis 0 (trials, seeds, blocks): std (ddof=1) / sqrt(n)."""
    values = np.asarray(values)  # its own dtype: the checks' figures stay what they were
    return values.std(axis=0, ddof=1) / math.sqrt(len(values))


def compare_within_spread(new: np.ndarray, ref: np.ndarray, n_se: float = 2.0) -> str:
    """'larger', 'same' or 'smaller': the mean of the per-block figures ``new`` against ``ref``,
    'same' when the difference is within ``n_se`` standard errors of the two blocks' spread."""
    new, ref = np.asarray(new, dtype=float), np.asarray(ref, dtype=float)
    se = np.sqrt(new.var(ddof=1) / len(new) + ref.var(ddof=1) / len(ref))
    diff = new.mean() - ref.mean()
    if abs(diff) <= n_se * se:
        return "same"
    return "larger" if diff > 0 else "smaller"


def finite_number(value) -> float | None:
    """``value`` as a finite float, or None (a bool, a string, None or a non-finite number)."""
    if isinstance(value, bool | str) or value is None:
        return None
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def finite_array(value, n: int = 3) -> np.ndarray | None:
    """``value`` as a flat float array of ``n`` finite numbers (one per joint), or None."""
    try:
        a = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        return None
    return a if a.shape == (n,) and np.isfinite(a).all() else None


def float_arrays(value, n: int) -> tuple[np.ndarray, ...] | None:
    """``value``, what a student's function returned, as its ``n`` float arrays (``(low, high)``);
    None where it is not ``n`` things that are arrays of numbers."""
    try:
        arrays = tuple(np.asarray(v, dtype=float) for v in value)
    except (TypeError, ValueError):
        return None
    return arrays if len(arrays) == n else None
