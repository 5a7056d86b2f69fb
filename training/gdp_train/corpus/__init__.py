"""The synthetic talking-face corpus: rigs, articulation teacher, TTS speech, writers."""
