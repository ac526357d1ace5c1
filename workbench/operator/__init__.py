"""The neural operator: DeepONet model, data, training, safe checkpoints, DeepXDE import.

Modules: :mod:`.model` (architecture, ``predict``, autograd-free exact derivatives),
:mod:`.data` (datasets from the kernel solver), :mod:`.train`, :mod:`.evaluate`,
:mod:`.io` (safetensors + JSON sidecar), :mod:`.deepxde` (import of DeepXDE state_dicts),
:mod:`.single_plant` (a certifiable full-kernel network for one plant: :func:`fit_single_plant`).
"""

from .io import load_model as load_model
from .io import save_model as save_model
from .model import ModelConfig as ModelConfig
from .model import OperatorModel as OperatorModel
from .model import derivatives as derivatives
from .model import paper_config as paper_config
from .model import paper_grid as paper_grid
from .single_plant import fit_single_plant as fit_single_plant
from .single_plant import train_single_plant as train_single_plant
