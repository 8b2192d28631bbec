"""Named configurations over the parameters, each with an artifact root of its own: what
the belief-value configurations (:mod:`.belief_configs`) and the experiments
(:mod:`.experiments`) share.

A configuration ``<name>`` of a family ``<prefix>`` is the profile
``pipeline/profiles/<prefix><name>.yaml`` (also usable alone as ``--profile``), laid over
the parameters key by key; ``default`` has no overrides. Its artifact root is
``experiments/<prefix><name>/``, which links to the main root's scenes, BS maps and UAV-map
memo (all content-addressed). Its trainings: :mod:`.profile_training`.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Sequence
from pathlib import Path

import yaml

from ..artifacts import MANIFEST, ArtifactLayout, run_first
from ..config import Params, default_params_path, params_from_dict, with_profile
from ..errors import ConfigError

__all__ = ["DEFAULT", "Family"]

DEFAULT = "default"


def _profiles() -> Path:
    """The profiles' folder, beside the parameters' file."""
    return default_params_path().parent / "profiles"


@dataclasses.dataclass(frozen=True)
class Family:
    """One family of configurations.

    Attributes
    ----------
    prefix
        The profiles' file-name prefix (``belief-value-``, ``experiment-``).
    what
        What one configuration is called in messages (``belief-value configuration``).
    """

    prefix: str
    what: str

    def profile(self, name: str) -> Path:
        """``pipeline/profiles/<prefix><name>.yaml``."""
        return _profiles() / f"{self.prefix}{name}.yaml"

    def names(self) -> tuple[str, ...]:
        """``default``, then every profile's name of the family, sorted."""
        found = sorted(
            p.stem.removeprefix(self.prefix) for p in _profiles().glob(f"{self.prefix}*.yaml")
        )
        return (DEFAULT, *found)

    def check(self, name: str) -> str:
        """``name``, or a :class:`ConfigError` naming the configurations there are."""
        known = self.names()
        if name not in known:
            raise ConfigError(
                f"no {self.what} is named {name!r}; the configurations: {', '.join(known)} "
                f"(a new one is a profile {self.profile(name)})."
            )
        return name

    def params(self, params: Params, name: str) -> Params:
        """``params`` with the configuration's profile laid over them, key by key."""
        self.check(name)
        if name == DEFAULT:
            return params
        path = self.profile(name)
        try:
            overlay = yaml.safe_load(path.read_text(encoding="utf-8"))
        except yaml.YAMLError as exc:
            raise ConfigError(
                f"the {self.what} {str(path)!r} is not valid YAML: {' '.join(str(exc).split())}"
            ) from None
        return params_from_dict(with_profile(params.to_dict(), overlay, str(path)))

    def layout(self, main: ArtifactLayout, name: str, create: bool = True) -> ArtifactLayout:
        """The configuration's artifact root; with ``create``, made with links to the main
        root's scenes, BS maps and UAV-map memo where it lacks them."""
        layout = main.experiments(f"{self.prefix}{name}")
        if create:
            layout.root.mkdir(parents=True, exist_ok=True)
            for folder in ("scenes", "radiomaps", "uav-maps"):
                link = layout.root / folder
                if not link.exists():
                    os.symlink(os.path.relpath(main.root / folder, layout.root), link)
        return layout

    def require_models(
        self,
        main: ArtifactLayout,
        name: str,
        methods: Sequence[str],
        seeds: Sequence[int],
        command: str,
    ) -> None:
        """Check that the configuration holds a model of every method and seed, else an
        :class:`~sparsepilot.errors.ArtifactError` naming ``command``; nothing is created."""
        layout = self.layout(main, name, create=False)
        for method in methods:
            for seed in seeds:
                if not (layout.model(method, seed) / MANIFEST).is_file():
                    raise run_first(
                        f"the {name!r} {self.what} has no {method} model for seed {seed}", command
                    )
