# Pathfinder dashboard, simulation mode by default.
#   docker compose up --build        then open http://127.0.0.1:8000/ (this machine only;
#                                    docker-compose.yml says how to open it to the network)
# The container binds 0.0.0.0, so the server insists on a token: on first start it writes a
# fresh one to /data/token.txt (a named volume); read it with
#   docker compose exec pathfinder cat /data/token.txt
# or mount your own file there. Recordings go to /data/runs.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1 PIP_NO_CACHE_DIR=1
WORKDIR /src
COPY pyproject.toml README.md hatch_build.py ./
COPY pathfinder ./pathfinder
COPY static ./static
# The slim image has no C compiler, and the dashboard runs in real time: pure Python, no
# mypyc attempt.  (uvicorn's WebSocket implementation, websockets, is a dependency.)
RUN PATHFINDER_PURE=1 pip install . \
    && useradd --create-home --uid 1000 --groups dialout pathfinder \
    && mkdir -p /data \
    && chown pathfinder /data

USER pathfinder
WORKDIR /data
VOLUME /data
EXPOSE 8000
HEALTHCHECK --interval=30s --timeout=3s \
  CMD python -c "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/')"
CMD ["pathfinder", "serve", "--host", "0.0.0.0", "--port", "8000", \
     "--token-file", "/data/token.txt", "--make-token", "--runs-dir", "/data/runs"]
