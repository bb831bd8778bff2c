"""The paper's networks (App. A3): observation encoder, language head, actor and twin critic.

The split that matters for distribution: a :class:`Policy` (observation encoder + language
head + actor head) is all a rollout worker needs; the critics and target networks stay with
the learner. Feature sizes are computed from dummy inputs, never written down.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0


@dataclass(frozen=True)
class ObsSpec:
    """What the policy observes: a flat state vector, or RGB images of named views."""

    kind: str
    """``state`` or ``rgb``."""
    state_dim: int = 0
    views: tuple[str, ...] = ()
    image_size: int = 128

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "state_dim": self.state_dim,
            "views": list(self.views),
            "image_size": self.image_size,
        }

    @classmethod
    def from_dict(cls, d: dict) -> ObsSpec:
        return cls(d["kind"], int(d["state_dim"]), tuple(d["views"]), int(d["image_size"]))


class ImageEncoder(nn.Module):
    """Per-view conv stack: kernels 7/5/3, strides 4/3/2, channels 4/8/16, no padding, ReLU."""

    def __init__(self, views: tuple[str, ...], image_size: int):
        super().__init__()
        self.views = views
        self.convs = nn.ModuleDict(
            {
                v: nn.Sequential(
                    nn.Conv2d(3, 4, 7, 4),
                    nn.ReLU(),
                    nn.Conv2d(4, 8, 5, 3),
                    nn.ReLU(),
                    nn.Conv2d(8, 16, 3, 2),
                    nn.ReLU(),
                    nn.Flatten(),
                )
                for v in views
            }
        )
        # Channels-last kernels read the prepared views (channels-last memory) without a
        # reorder per convolution; the values are the same.
        self.convs.to(memory_format=torch.channels_last)
        with torch.no_grad():
            dummy = torch.zeros(1, 3, image_size, image_size)
            self.out_dim = sum(int(self.convs[v](dummy).shape[1]) for v in views)

    def prepare(self, obs: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """uint8 (B, H, W, 3) views -> float in [0, 1], channels first; prepared (float) views
        pass as they are, so images must arrive as uint8.
        Converted before the permute (contiguous memory, 3x faster, the same values), once per
        batch however many encoders then read it."""
        views = set(self.views)
        return {
            k: v.float().div_(255.0).permute(0, 3, 1, 2) if k in views and v.dtype == torch.uint8 else v
            for k, v in obs.items()
        }

    def forward(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        obs = self.prepare(obs)
        return torch.cat([self.convs[v](obs[v]) for v in self.views], 1)


class StateEncoder(nn.Module):
    """One fully connected layer (128, ReLU) over the flat state vector."""

    def __init__(self, state_dim: int, width: int = 128):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(state_dim, width), nn.ReLU())
        self.out_dim = width

    def prepare(self, obs: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        return obs

    def forward(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        return self.net(obs["state"])


class FeatureEncoder(nn.Module):
    """Observation encoder plus, for language-conditioned methods, the language head
    (one fully connected layer to 128, ReLU) over the frozen description embedding."""

    def __init__(self, spec: ObsSpec, embed_dim: int | None, language_width: int = 128):
        super().__init__()
        self.obs = ImageEncoder(spec.views, spec.image_size) if spec.kind == "rgb" else StateEncoder(spec.state_dim)
        self.language = nn.Sequential(nn.Linear(embed_dim, language_width), nn.ReLU()) if embed_dim else None
        self.embed_dim = embed_dim
        self.out_dim = self.obs.out_dim + (language_width if embed_dim else 0)

    def prepare(self, obs: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """Observations as the encoder computes on them (images as floats), for a batch that
        several encoders read (the online and the target encoder)."""
        return self.obs.prepare(obs)

    def forward(self, obs: dict[str, torch.Tensor], language: torch.Tensor | None) -> torch.Tensor:
        features = self.obs(obs)
        if self.language is not None:
            features = torch.cat([features, self.language(language)], 1)
        return features


def _head(in_dim: int, hidden: int, out_dim: int) -> nn.Sequential:
    """Two hidden layers, LayerNorm on the first (the paper's heads)."""
    return nn.Sequential(
        nn.Linear(in_dim, hidden),
        nn.LayerNorm(hidden),
        nn.ReLU(),
        nn.Linear(hidden, hidden),
        nn.ReLU(),
        nn.Linear(hidden, out_dim),
    )


class ActorHead(nn.Module):
    """Tanh-squashed Gaussian policy head."""

    def __init__(self, feature_dim: int, action_dim: int, hidden: int):
        super().__init__()
        self.net = _head(feature_dim, hidden, 2 * action_dim)

    def forward(
        self, features: torch.Tensor, deterministic: bool = False, generator: torch.Generator | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        mean, log_std = self.net(features).chunk(2, -1)
        log_std = LOG_STD_MIN + 0.5 * (LOG_STD_MAX - LOG_STD_MIN) * (torch.tanh(log_std) + 1)
        if deterministic:
            return torch.tanh(mean), torch.zeros(mean.shape[0], device=mean.device)
        std = log_std.exp()
        noise = torch.randn(mean.shape, generator=generator, device=mean.device, dtype=mean.dtype)
        pre_tanh = mean + std * noise
        action = torch.tanh(pre_tanh)
        log_prob = (-0.5 * noise.pow(2) - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)
        log_prob = log_prob - (2 * (math.log(2) - pre_tanh - F.softplus(-2 * pre_tanh))).sum(-1)  # tanh correction
        return action, log_prob


class TwinCritic(nn.Module):
    def __init__(self, feature_dim: int, action_dim: int, hidden: int):
        super().__init__()
        self.q1 = _head(feature_dim + action_dim, hidden, 1)
        self.q2 = _head(feature_dim + action_dim, hidden, 1)

    def forward(self, features: torch.Tensor, action: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        x = torch.cat([features, action], 1)
        return self.q1(x).squeeze(-1), self.q2(x).squeeze(-1)


class Policy(nn.Module):
    """What a rollout worker holds: encoder + language head + actor head, nothing else."""

    def __init__(self, spec: ObsSpec, embed_dim: int | None, action_dim: int, hidden: int):
        super().__init__()
        self.encoder = FeatureEncoder(spec, embed_dim)
        self.actor = ActorHead(self.encoder.out_dim, action_dim, hidden)

    @torch.no_grad()
    def act(
        self,
        obs: dict[str, torch.Tensor],
        language: torch.Tensor | None,
        deterministic: bool = False,
        generator: torch.Generator | None = None,
    ) -> torch.Tensor:
        return self.actor(self.encoder(obs, language), deterministic, generator)[0]

    def flat_weights(self) -> np.ndarray:
        """All parameters as one float32 vector: what the learner broadcasts (one ray.put)."""
        return torch.cat([p.detach().reshape(-1) for p in self.parameters()]).cpu().numpy().astype(np.float32)

    def load_flat_weights(self, flat: np.ndarray) -> None:
        flat = torch.as_tensor(flat)
        total = sum(p.numel() for p in self.parameters())
        if flat.numel() != total:
            raise ValueError(f"weight vector has {flat.numel()} values; this policy has {total} parameters")
        offset = 0
        with torch.no_grad():
            for p in self.parameters():
                p.copy_(flat[offset : offset + p.numel()].view_as(p))
                offset += p.numel()


def count_parameters(module: nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())
