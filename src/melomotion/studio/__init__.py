"""The studio: a web app on the same pipeline as the command line (extra ``studio``).

``melomotion studio`` serves :func:`melomotion.studio.app.create_app` with uvicorn on 127.0.0.1.
"""
