"""A trained actor's weights in the layout ``snake quantize --weights`` reads (docs/policy.md).

The firmware runs ``tanh(l3(relu(l2(relu(l1(observation))))))``: three fully connected layers,
``l{k}.weight`` of shape ``[outputs, inputs]`` and ``l{k}.bias`` of ``[outputs]``, float32, the
PyTorch layout. ``save_actor`` writes any three such layers; ``from_sb3`` and ``from_torch`` take
them out of a Stable-Baselines3 TD3/DDPG actor or any torch module whose ``Linear`` layers, in
order, are that network (RLlib's SAC policy head among them: its last layer's first half, the mean,
is the action). An actor trained with ``residual=True`` is saved with the environment's
``residual_base``, which the quantizer puts in the blob and the firmware adds the actions to.
"""

from __future__ import annotations

import json

import numpy as np

Layer = tuple[np.ndarray, np.ndarray]


def save_actor(layers: list[Layer], path: str, residual_base: str | None = None) -> None:
    """Writes three ``(weight, bias)`` layers to ``path`` (safetensors), checking that they chain;
    with ``residual_base`` (an environment's), the actor is residual over that base."""
    from safetensors.numpy import save_file

    metadata = None
    if residual_base is not None:
        try:
            base = json.loads(residual_base)
        except (TypeError, ValueError) as e:
            raise ValueError(f"residual_base: not the JSON an environment's residual_base gives ({e})") from None
        if not isinstance(base, dict):
            raise ValueError(f"residual_base: not the JSON an environment's residual_base gives: {residual_base}")
        metadata = {"residual": residual_base}

    if len(layers) != 3:
        raise ValueError(f"the firmware's actor has 3 layers, got {len(layers)}")
    tensors = {}
    inputs = None
    for k, (weight, bias) in enumerate(layers, start=1):
        weight = np.ascontiguousarray(weight, dtype=np.float32)
        bias = np.ascontiguousarray(bias, dtype=np.float32)
        if weight.ndim != 2 or bias.shape != (weight.shape[0],):
            raise ValueError(f"l{k}: weight {weight.shape} and bias {bias.shape} are not a layer")
        if inputs is not None and weight.shape[1] != inputs:
            raise ValueError(f"l{k}: takes {weight.shape[1]} inputs, l{k - 1} gives {inputs}")
        if not (np.isfinite(weight).all() and np.isfinite(bias).all()):
            raise ValueError(f"l{k}: weights must be finite")
        tensors[f"l{k}.weight"], tensors[f"l{k}.bias"] = weight, bias
        inputs = weight.shape[0]
    save_file(tensors, path, metadata=metadata)


def from_torch(module, action_len: int | None = None) -> list[Layer]:
    """The ``Linear`` layers of a torch module, in order; with ``action_len``, the last layer keeps
    its first ``action_len`` outputs (the mean of a Gaussian head that also outputs log-stds)."""
    import torch

    linears = [m for m in module.modules() if isinstance(m, torch.nn.Linear)]
    layers = [(m.weight.detach().cpu().numpy(), m.bias.detach().cpu().numpy()) for m in linears]
    if action_len is not None and layers:
        w, b = layers[-1]
        layers[-1] = (w[:action_len], b[:action_len])
    return layers


def from_sb3(model) -> list[Layer]:
    """The deterministic actor of a Stable-Baselines3 TD3 or DDPG model (``model.actor.mu``)."""
    return from_torch(model.actor.mu)
