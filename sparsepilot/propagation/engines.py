"""The engine registry: every radio-map engine by name, behind one protocol.

Each engine is registered as a factory ``(radio, fidelity) -> RadioSolver``
(:class:`~.solver.RadioSolver`: a callable ``solver(geometry, tx, grid, seed)`` returning
an immutable :class:`~.radiomap.RadioMap`). Built in:

- ``"embree"``: this package's engine (:class:`~.embree_engine.EmbreeSolver`);
- ``"sionna"``: Sionna RT (:class:`~.sionna_engine.SionnaSolver`), registered lazily: its
  module is imported, and its install checked (:func:`~.sionna_engine.check_sionna`),
  only when a Sionna solver is asked for, so that only who uses it needs the ``sionna``
  extra.
"""

from __future__ import annotations

from collections.abc import Callable

from ..config import RadioParams
from ..errors import RadioMapError
from .embree_engine import EmbreeSolver
from .solver import RadioSolver

__all__ = ["EngineFactory", "engine_names", "register_engine", "solver_for"]

#: What an engine is registered as: ``factory(radio, fidelity)``, where a fidelity of
#: ``None`` takes ``radio.fidelity``.
EngineFactory = Callable[[RadioParams, str | None], RadioSolver]


def _embree(radio: RadioParams, fidelity: str | None) -> RadioSolver:
    return EmbreeSolver(radio, fidelity)


def _sionna(radio: RadioParams, fidelity: str | None) -> RadioSolver:
    from .sionna_engine import SionnaSolver, check_sionna

    check_sionna()
    return SionnaSolver(radio, fidelity)


_ENGINES: dict[str, EngineFactory] = {"embree": _embree, "sionna": _sionna}


def register_engine(name: str, factory: EngineFactory) -> None:
    """Register ``factory`` as engine ``name``.

    Raises
    ------
    RadioMapError
        If an engine of that name is registered already.
    """
    if name in _ENGINES:
        raise RadioMapError(f"engine {name!r} is registered already.")
    _ENGINES[name] = factory


def engine_names() -> tuple[str, ...]:
    """The registered engines' names, in the order they were registered."""
    return tuple(_ENGINES)


def solver_for(engine: str, radio: RadioParams, fidelity: str | None = None) -> RadioSolver:
    """The solver of ``engine`` at ``fidelity`` (``None``: ``radio.fidelity``).

    Raises
    ------
    RadioMapError
        If no engine of that name is registered (the error names the registered ones),
        or the engine cannot run here (Sionna without its extra).
    """
    try:
        factory = _ENGINES[engine]
    except KeyError:
        raise RadioMapError(
            f"engine {engine!r} is not one of {', '.join(engine_names())}."
        ) from None
    return factory(radio, fidelity)
