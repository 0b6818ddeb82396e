"""Monte-Carlo block error rate of a block code over a channel, stopping on an error target."""

from __future__ import annotations

from collections.abc import Callable

import torch
from torch import Tensor

from effcomm.channels import Channel
from effcomm.codes import Hamming74
from effcomm.stats import Estimate, binomial_estimate

__all__ = ["hamming_bler", "simulate_bler"]


def simulate_bler(
    modulate: Callable[[Tensor], Tensor],
    decode: Callable[[Tensor], Tensor],
    channel: Channel,
    num_messages: int,
    max_errors: int = 200,
    max_blocks: int = 10_000_000,
    batch_size: int = 200_000,
    generator: torch.Generator | None = None,
    device: torch.device | str = "cpu",
) -> Estimate:
    """BLER by Monte Carlo, in batches, until ``max_errors`` block errors or ``max_blocks`` blocks.

    Each block is a new episode of the channel (``channel.reset()`` before each batch), messages
    are uniform over ``num_messages``.

    Args:
        modulate: message integers ``[B]`` -> channel inputs ``[B, M]``.
        decode: channel outputs ``[B, M]`` -> message integers ``[B]``.
        channel: the channel.
        generator: source of the messages and of the channel noise.

    Returns:
        :class:`~effcomm.stats.Estimate` of the BLER (value, 95% half-width, blocks simulated).
    """
    if max_errors < 1 or max_blocks < 1 or batch_size < 1:
        raise ValueError("max_errors, max_blocks and batch_size must be >= 1")
    device = torch.device(device)
    if generator is None:
        generator = torch.Generator(device=device).manual_seed(0)
    errors = blocks = 0
    while errors < max_errors and blocks < max_blocks:
        b = min(batch_size, max_blocks - blocks)
        m = torch.randint(num_messages, (b,), generator=generator, device=device)
        channel.reset()
        y = channel(modulate(m), generator=generator)
        errors += int((decode(y) != m).sum())
        blocks += b
    return binomial_estimate(errors, blocks)


def hamming_bler(
    channel: Channel,
    soft: bool = False,
    max_errors: int = 200,
    max_blocks: int = 10_000_000,
    generator: torch.Generator | None = None,
    device: torch.device | str = "cpu",
) -> Estimate:
    """BPSK Hamming(7,4) BLER over ``channel``: syndrome decoding of hard decisions (the paper's
    HAMMING column), or soft-decision maximum-likelihood decoding that knows the channel
    (``soft=True``, our HAMMING (SOFT) column; over bursty noise the likelihood marginalises the
    hidden noise states, see :meth:`~effcomm.channels.BurstNoise.log_likelihood`)."""
    code = Hamming74(device)
    if soft:

        def decode(y: Tensor) -> Tensor:
            return code.decode_ml(y, channel)
    else:
        decode = code.decode_hard_symbols
    return simulate_bler(
        code.modulate,
        decode,
        channel,
        16,
        max_errors,
        max_blocks,
        generator=generator,
        device=device,
    )
