"""Reading mission files: YAML text in, a validated :class:`~.model.Mission` out.

Every problem, from a YAML syntax error to a misspelt signal inside a spec string, is a
:class:`~stlcg_cli.errors.SpecError` at the file, line and column of the offending node, saying
what was expected. The whole file is validated before anything is computed from it. The schema
is documented in the README (section "Mission files") and, for editors, in
``stlcg_cli/schemas/mission.schema.json``.

The reader is split by section: ``_reading`` (names, limits, helpers, located errors),
``_read_formulas`` (signals, formulas, spec, regions, groups), ``_read_design`` (design and
exogenous), ``_read_extras`` (constraints, cost, planner); this module joins them and reads
the top level, dynamics and time.
"""

from __future__ import annotations

from pathlib import Path

from yaml.nodes import MappingNode, Node

from ..dynamics.base import DISCRETIZATIONS, Model, euler
from ..dynamics.registry import get_model
from ..errors import SpecError, did_you_mean
from ..limits import HORIZON_STEPS, check_nesting
from ..stl.parser import (
    resolve_references,
)
from ._read_agents import AgentSections, Fleet
from ._read_design import DesignSections
from ._read_extras import ExtraSections
from ._read_formulas import FormulaSections
from ._reading import (
    _MISPLACED,
    MULTIPLE_TOLERANCE,
    _fmt,
    _Parsed,
)

# the section names and settings the schema test compares with (they live in _reading)
from ._reading import AGENT_KEYS as AGENT_KEYS
from ._reading import AGENT_REQUIRED as AGENT_REQUIRED
from ._reading import DESIGN_KINDS as DESIGN_KINDS
from ._reading import FLEET_REQUIRED as FLEET_REQUIRED
from ._reading import INTERPOLATIONS as INTERPOLATIONS
from ._reading import PER_AGENT as PER_AGENT
from ._reading import PLANNER_KEYS as PLANNER_KEYS
from ._reading import PLANNER_METHODS as PLANNER_METHODS
from ._reading import PLANNER_OBJECTIVES as PLANNER_OBJECTIVES
from ._reading import PLANNER_SWITCHES as PLANNER_SWITCHES
from ._reading import REQUIRED as REQUIRED
from ._reading import TOP_LEVEL as TOP_LEVEL
from .model import Mission
from .yamlnodes import compose

__all__ = ["load_mission", "parse_mission"]


def load_mission(path: str | Path) -> Mission:
    """Read and validate a mission file; SpecError (file, line, column) for any problem."""
    from ..io import read_text_file

    text = read_text_file(path, "mission file", encoding="utf-8-sig", source=str(path))
    return parse_mission(text, source=str(path))


def parse_mission(text: str, source: str | None = None) -> Mission:
    """Validate mission YAML text; ``source`` names the file in error messages."""
    return _Reader(compose(text, source)).mission()


class _Reader(FormulaSections, DesignSections, ExtraSections, AgentSections):
    """Reads one composed mission document, section by section."""

    # ------------------------------------------------------------------ the whole file

    def mission(self) -> Mission:
        doc = self.doc
        root = doc.root
        if root is None:
            raise SpecError(
                "the mission file is empty; it needs at least "
                + ", ".join(REQUIRED),
                text=doc.text, line=1, column=1, source=doc.source,
            )
        if not isinstance(root, MappingNode):
            raise self.err(
                f"a mission file must be a mapping of keys ({', '.join(REQUIRED)}, ...), got "
                f"{doc.describe(root, 'the mission')}",
                root,
            )
        keys = {key for key, _, _ in doc.mapping(root, "the mission")}
        fleet_mission = "agents" in keys
        if not fleet_mission and {"dynamics", "design"} - keys and {"name", "time", "spec"} <= keys:
            missing = [k for k in ("dynamics", "design") if k not in keys]
            raise self.err(
                f"the mission is missing the required key{'s' if len(missing) > 1 else ''} "
                + ", ".join(f"'{k}'" for k in missing)
                + " (a mission of several agents gives each its own under agents: instead)",
                root)
        top = doc.fields(root, "the mission", TOP_LEVEL,
                         required=FLEET_REQUIRED if fleet_mission else REQUIRED,
                         explain=_MISPLACED)

        name = doc.string(top["name"][1], "name")
        description = (
            doc.string(top["description"][1], "description", nonempty=False).strip()
            if "description" in top
            else ""
        )
        fleet: Fleet | None = None
        if fleet_mission:
            for key in PER_AGENT:
                if key in top:
                    raise self.err(
                        f"{key}: in a mission with agents, each agent has its own {key} "
                        f"(agents.NAME.{key})", top[key][0])
            horizon, dt, steps = self.time(top["time"][1])
            fleet = self.agents(top["agents"][1], dt, steps)
            self.agent_table = fleet.agents
            model, params = fleet.model, fleet.params
            fixed: dict[str, float] = fleet.fixed
            fixed_nodes: dict[str, Node] = {}
        else:
            model, params = self.dynamics(top["dynamics"][1])
            horizon, dt, steps = self.time(top["time"][1])
            fixed, fixed_nodes = self.initial_state(top.get("initial_state"), model)
        signals, signal_texts = self.signals(top.get("signals"), model)
        if fleet is not None:
            signals, signal_texts = ({**fleet.signals, **signals},
                                     {**fleet.signal_texts, **signal_texts})
        known = {*signals, *model.states, *model.inputs, "t"}
        self.region_table, self.group_table = self.regions_and_groups(top, model, signals)
        parsed = self.formulas(top.get("formulas"), model, signals)
        spec_node, spec_text = self.stl_text(top["spec"][1], "spec")
        spec = _Parsed("spec", spec_node, spec_text, self.parse_formula(spec_node, spec_text))
        for p in [*parsed.values(), spec]:
            self.check_formula(p, known, parsed)
            self.check_intervals(p, dt)
        formulas = self.resolve(parsed)
        spec_formula = resolve_references(spec.formula, formulas)
        # named formulas nest and repeat once resolved: the spec as a whole must fit the limits
        check_nesting(spec_formula, lambda message, span: self.err(message, spec_node))
        if fleet is not None:
            design, exogenous = fleet.design, fleet.exogenous
        else:
            design = self.design(top["design"][1], model, steps)
            exogenous = self.exogenous(top.get("exogenous"), model, fixed_nodes)
        cost = self.cost(top.get("cost"), model)
        constraints = self.constraints(top.get("constraints"), model, signals, dt, steps)
        if fleet is not None:
            cost = self.joined_cost(fleet, cost, top["cost"][1] if "cost" in top else None)
            for key in fleet.constraints:
                if key in constraints:
                    raise self.err(f"constraint '{key}' is also agent '{key.split('.')[0]}''s "
                                   "own constraint; give it another name",
                                   top["constraints"][1])
            constraints = {**fleet.constraints, **constraints}
        planner = self.planner(top.get("planner"))

        # The fixed part of the problem; exogenous components (chi) are overlaid on it, their
        # nominal values live in their boxes.
        initial_state = {s: fixed.get(s, 0.0) for s in model.states}
        all_params = {k: float(v) for k, v in model.params.items()}
        all_params.update(params)

        return Mission(
            name=name,
            model=model,
            params=all_params,
            horizon=horizon,
            dt=dt,
            initial_state=initial_state,
            signals=signals,
            formulas=formulas,
            spec=spec_formula,
            design=design,
            exogenous=exogenous,
            cost=cost,
            constraints=constraints,
            planner=planner,
            description=description,
            source=doc.source,
            text=doc.text,
            signal_texts=signal_texts,
            formula_texts={k: p.text for k, p in parsed.items()},
            spec_text=spec_text,
            regions=dict(self.region_table),
            groups=dict(self.group_table),
            agents=dict(self.agent_table),
        )

    # ------------------------------------------------------------------ dynamics and time

    def dynamics(self, node: Node) -> tuple[Model, dict[str, float]]:
        doc = self.doc
        f = doc.fields(node, f"{self.prefix}dynamics", ("model", "params", "discretization"),
                       required=("model",))
        model_node = f["model"][1]
        model_id = doc.string(model_node, f"{self.prefix}dynamics.model")
        model = self.models.get((model_id, "exact"))
        if model is None:
            try:
                model = self.models[model_id, "exact"] = get_model(model_id)
            except SpecError as error:
                raise self.err(error.message, model_node) from None
        params: dict[str, float] = {}
        if "params" in f:
            for key, key_node, value_node in doc.mapping(f["params"][1],
                                                         f"{self.prefix}dynamics.params"):
                self.check_param(key, key_node, model, f"{self.prefix}dynamics.params")
                params[key] = doc.number(value_node, f"{self.prefix}dynamics.params.{key}")
                problem = model.param_problem(key, params[key])
                if problem is not None:
                    raise self.err(f"{self.prefix}dynamics.params.{key}: {problem}, got "
                                   f"{_fmt(params[key])}", value_node)
        if "discretization" in f:
            how_node = f["discretization"][1]
            how = doc.string(how_node, f"{self.prefix}dynamics.discretization")
            if how not in DISCRETIZATIONS:
                raise self.err(f"{self.prefix}dynamics.discretization must be one of "
                               f"{', '.join(DISCRETIZATIONS)}, got '{how}'"
                               f"{did_you_mean(how, list(DISCRETIZATIONS))}", how_node)
            if how == "euler":
                exact = model
                model = self.models.get((model_id, "euler"))
                if model is None:
                    try:
                        model = self.models[model_id, "euler"] = euler(exact)
                    except SpecError as error:
                        raise self.err(error.message, how_node) from None
        return model, params

    def time(self, node: Node) -> tuple[float, float, int]:
        doc = self.doc
        f = doc.fields(node, "time", ("horizon", "dt"), required=("horizon", "dt"))
        dt_node, horizon_node = f["dt"][1], f["horizon"][1]
        dt = doc.number(dt_node, "time.dt")
        if dt <= 0:
            raise self.err(f"time.dt must be a positive number of seconds, got {_fmt(dt)}",
                           dt_node)
        horizon = doc.number(horizon_node, "time.horizon")
        if horizon <= 0:
            raise self.err(
                f"time.horizon must be a positive number of seconds, got {_fmt(horizon)}",
                horizon_node,
            )
        ratio = horizon / dt
        if not ratio <= HORIZON_STEPS + 1:  # also inf: a subnormal dt such as 1e-320
            raise self.err(
                f"time.horizon / time.dt is {ratio:.3g} steps, above the limit of "
                f"{HORIZON_STEPS:,}", dt_node,
            )
        steps = round(ratio)
        if abs(ratio - steps) > MULTIPLE_TOLERANCE * max(1.0, abs(ratio)) or steps < 1:
            raise self.err(
                f"time.horizon {_fmt(horizon)} s must be a whole number of steps of "
                f"dt = {_fmt(dt)} s (it is {ratio:.6g} steps)",
                horizon_node,
            )
        if steps > HORIZON_STEPS:
            raise self.err(
                f"time.horizon / time.dt is {steps:,} steps, above the limit of "
                f"{HORIZON_STEPS:,}", horizon_node,
            )
        return horizon, dt, int(steps)

    def initial_state(
        self, entry: tuple[Node, Node] | None, model: Model
    ) -> tuple[dict[str, float], dict[str, Node]]:
        values: dict[str, float] = {}
        nodes: dict[str, Node] = {}
        if entry is None:
            return values, nodes
        for key, key_node, value_node in self.doc.mapping(entry[1], f"{self.prefix}initial_state"):
            self.check_state(key, key_node, model, f"{self.prefix}initial_state")
            values[key] = self.doc.number(value_node, f"{self.prefix}initial_state.{key}")
            nodes[key] = key_node
        return values, nodes
