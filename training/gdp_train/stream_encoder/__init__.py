"""A Whisper encoder fine-tuned for streaming: trained so that a short sliding window's last frames
match what the offline encoder gives those frames with the whole clip around them (see
`train.py`)."""
