"""Training loops, one module per problem."""

from effcomm.train.channel_coding import (
    COLUMNS,
    DEFAULT_TRAIN_SNR_DB,
    METHODS,
    REVISION,
    TrainedCode,
    codebook_summary,
    default_config,
    hamming_codebook_summary,
    train_channel_code,
)

__all__ = [
    "COLUMNS",
    "DEFAULT_TRAIN_SNR_DB",
    "METHODS",
    "REVISION",
    "TrainedCode",
    "codebook_summary",
    "default_config",
    "hamming_codebook_summary",
    "train_channel_code",
]
