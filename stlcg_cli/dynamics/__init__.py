"""Differentiable dynamics models and their registry."""

from .base import Model as Model
from .base import Step as Step
from .registry import ENTRY_POINT_GROUP as ENTRY_POINT_GROUP
from .registry import all_models as all_models
from .registry import get_model as get_model
from .registry import model_ids as model_ids
