"""Sentences in other languages for training (corpus.multilingual_tts)."""


def test_multilingual_sentences_join_the_corpus_with_their_own_phones(smoke, tmp_path):
    import shutil

    from gdp_train.corpus.alignments import read_phones_tsv
    from gdp_train.corpus.layout import read_subjects
    from gdp_train.corpus.multilingual_tts import add_languages, sentences

    assert sentences("es", 3, 0) == sentences("es", 3, 0) != sentences("es", 3, 1)
    corpus = tmp_path / "corpus"
    shutil.copytree(smoke, corpus)
    add_languages(corpus, ["es", "ja"], 2, seed=0, styles_per_clip=1, val_share=0.0)
    meta = read_subjects(corpus)
    assert [c["clip"] for c in meta["real_voices"]["espeak-es"]["clips"]] == ["es_000.wav", "es_001.wav"]
    seq = corpus / "S00/sequences/espeak_ja_000"
    assert (seq / "source.txt").read_text().strip() == "espeak:ja"
    phones = read_phones_tsv(seq / "phones.tsv")
    assert phones[-1][2] > 1.0 and {p for p, _, _ in phones} - {"pau"}
    assert (seq / "verts.npy").exists() and (seq / "audio.wav").exists()
