"""The bundled synthetic style demonstrations, installed as ``npst3_gym.style_demos``.

Read them with :func:`npst3_gym.motions.styles.load_style`; regenerate them with
``python -m npst3_gym.motions.style_generator generate --out style_demos``.
"""
