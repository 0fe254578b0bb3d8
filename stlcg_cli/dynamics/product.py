"""The product of several agents' models: one :class:`~.base.Model` for a whole fleet.

Each member is an agent (a name and a model); the product's states, inputs, disturbances and
parameters are the members' own, qualified by the agent's name (``r1.px``, ``r1.mass``), agent
by agent in the order given. Agents whose models are the same object form a group, and a
group's step is one ``vmap`` of the model's step over its agents, so the traced program (and
its compile time) does not grow with the number of agents, only with the number of distinct
models. A group of linear models steps with its stacked matrices, and the product's
``linear`` is the block-diagonal (A, B, E) of all members, which is what the mixed-integer
encoding and the certifier's affine engine read.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TypeVar

import jax
import jax.numpy as jnp
import numpy as np

from .base import Model, Step


def qualified(agent: str, name: str) -> str:
    """``agent.name``, the product's name of an agent's quantity or parameter."""
    return f"{agent}.{name}"


@dataclass(frozen=True)
class Group:
    """Agents that share one model, and where their quantities sit in the product's vectors:
    ``states[i]`` holds the product indices of agent i's states (in the model's order), and
    likewise for inputs and disturbances."""

    model: Model
    agents: tuple[str, ...]
    states: np.ndarray  # (agents, n) int
    inputs: np.ndarray  # (agents, m) int
    disturbances: np.ndarray  # (agents, n_w) int

    def stacked_params(self, params: Mapping[str, jax.Array]) -> dict[str, jax.Array]:
        """The group's parameters from the product's, one (agents,) array per name."""
        return {k: jnp.stack([jnp.asarray(params[qualified(a, k)]) for a in self.agents])
                for k in self.model.params}

    def stacked_linear(self, params: Mapping[str, jax.Array], dt: float
                       ) -> tuple[jax.Array, jax.Array, jax.Array]:
        """(A, B, E) of every agent of the group, stacked: (agents, n, n), (agents, n, m),
        (agents, n, n_w)."""
        linear = self.model.linear
        if linear is None:
            raise TypeError(f"model '{self.model.id}' is not linear")
        stacked = self.stacked_params(params)
        count = len(self.agents)
        if stacked:
            A, B, E = jax.vmap(lambda p: tuple(linear(p, dt)))(stacked)
            return A, B, E
        A, B, E = linear({}, dt)
        return (jnp.broadcast_to(A, (count, *A.shape)), jnp.broadcast_to(B, (count, *B.shape)),
                jnp.broadcast_to(E, (count, *E.shape)))


def make_groups(members: Sequence[tuple[str, Model]]) -> tuple[Group, ...]:
    """The members grouped by model object (first appearance first), with their indices."""
    offsets: list[tuple[int, int, int]] = []
    n = m = w = 0
    for _, model in members:
        offsets.append((n, m, w))
        n, m, w = n + len(model.states), m + len(model.inputs), w + len(model.disturbances)
    order: dict[int, list[int]] = {}
    for i, (_, model) in enumerate(members):
        order.setdefault(id(model), []).append(i)
    groups = []
    for indices in order.values():
        model = members[indices[0]][1]

        def block(which: int, size: int, idx: list[int] = indices) -> np.ndarray:
            return np.asarray([[offsets[i][which] + j for j in range(size)] for i in idx],
                              dtype=np.int64).reshape(len(idx), size)

        groups.append(Group(
            model=model,
            agents=tuple(members[i][0] for i in indices),
            states=block(0, len(model.states)),
            inputs=block(1, len(model.inputs)),
            disturbances=block(2, len(model.disturbances)),
        ))
    return tuple(groups)


def _inverse(groups: Sequence[Group], field: str, size: int) -> np.ndarray:
    """The permutation that puts the groups' concatenated blocks back in product order."""
    order = np.concatenate([getattr(g, field).reshape(-1) for g in groups]) if groups else (
        np.zeros(0, np.int64))
    inverse = np.empty(size, dtype=np.int64)
    inverse[order] = np.arange(size)
    return inverse


def product_model(members: Sequence[tuple[str, Model]], *, model_id: str = "fleet") -> Model:
    """The fleet of ``members`` (agent name, model) as one model (see the module docstring).

    Parameters keep each member's defaults, qualified; the product is linear when every member
    is.
    """
    groups = make_groups(members)
    states = tuple(qualified(a, s) for a, model in members for s in model.states)
    inputs = tuple(qualified(a, u) for a, model in members for u in model.inputs)
    disturbances = tuple(qualified(a, d) for a, model in members for d in model.disturbances)
    params = {qualified(a, k): float(v) for a, model in members for k, v in model.params.items()}
    back = _inverse(groups, "states", len(states))

    def discretize(p: Mapping[str, jax.Array], dt: float) -> Step:
        steps: list[Callable[[jax.Array, jax.Array, jax.Array], jax.Array]] = []
        for g in groups:
            steps.append(_group_step(g, p, dt))

        def step(x: jax.Array, u: jax.Array, w: jax.Array) -> jax.Array:
            parts = [f(x[g.states], u[g.inputs], w[g.disturbances]).reshape(-1)
                     for g, f in zip(groups, steps)]
            return jnp.concatenate(parts)[back]

        return step

    linear: Callable[[Mapping[str, jax.Array], float], tuple[jax.Array, ...]] | None = None
    if all(model.linear is not None for _, model in members):

        def block_linear(p: Mapping[str, jax.Array], dt: float) -> tuple[jax.Array, ...]:
            mats = [g.stacked_linear(p, dt) for g in groups]
            dtype = jnp.result_type(*(a.dtype for mat in mats for a in mat))
            out = []
            for which, (rows, cols) in enumerate(((len(states), len(states)),
                                                  (len(states), len(inputs)),
                                                  (len(states), len(disturbances)))):
                M = jnp.zeros((rows, cols), dtype)
                for g, mat in zip(groups, mats):
                    col_index = (g.states, g.inputs, g.disturbances)[which]
                    M = M.at[g.states[:, :, None], col_index[:, None, :]].set(
                        mat[which].astype(dtype))
                out.append(M)
            return tuple(out)

        linear = block_linear

    docs = {qualified(a, k): v for a, model in members for k, v in model.param_docs.items()}
    domains = {qualified(a, k): v for a, model in members
               for k, v in model.param_domains.items()}
    counts: dict[str, int] = {}
    for _, model in members:
        counts[model.id] = counts.get(model.id, 0) + 1
    summary = "fleet of " + ", ".join(f"{c} x {i}" for i, c in counts.items())
    return Model(
        id=model_id,
        summary=summary,
        states=states,
        inputs=inputs,
        disturbances=disturbances,
        params=params,
        discretize=_named(discretize, members),
        linear=None if linear is None else _named(linear, members),
        param_docs=docs,
        param_domains=domains,
    )


def _group_step(g: Group, p: Mapping[str, jax.Array], dt: float
                ) -> Callable[[jax.Array, jax.Array, jax.Array], jax.Array]:
    """One group's step over (agents, n) states, (agents, m) inputs, (agents, n_w)
    disturbances: the stacked matrices of a linear model, else a vmap of its step."""
    if g.model.linear is not None:
        A, B, E = g.stacked_linear(p, dt)

        def linear_step(x: jax.Array, u: jax.Array, w: jax.Array) -> jax.Array:
            return (jnp.einsum("aij,aj->ai", A, x) + jnp.einsum("aij,aj->ai", B, u)
                    + jnp.einsum("aij,aj->ai", E, w))

        return linear_step
    stacked = g.stacked_params(p)
    model = g.model

    def one(q: Mapping[str, jax.Array], x: jax.Array, u: jax.Array, w: jax.Array
            ) -> jax.Array:
        return model.discretize(q, dt)(x, u, w)

    if stacked:
        return lambda x, u, w: jax.vmap(one)(stacked, x, u, w)
    return lambda x, u, w: jax.vmap(lambda xi, ui, wi: one({}, xi, ui, wi))(x, u, w)


_F = TypeVar("_F", bound=Callable[..., object])


def _named(fn: _F, members: Sequence[tuple[str, Model]]) -> _F:
    """``fn`` attributed to the module of a member's model that is not this package's (a
    plugin), so that whoever keys compiled programs on package source sees a plugin inside."""
    for _, model in members:
        module = getattr(model.discretize, "__module__", "") or ""
        if not module.startswith("stlcg_cli."):
            setattr(fn, "__module__", module or "<plugin>")  # noqa: B010 (a function's)
            break
    return fn
