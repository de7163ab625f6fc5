# Pathfinder dashboard in simulation mode: docker compose up --build, then http://127.0.0.1:8000/
# The token is generated on first start; print it with:
#   docker compose exec pathfinder cat /data/token.txt
services:
  pathfinder:
    build: .
    image: pathfinder:latest
    command:
      - pathfinder
      - serve
      - --host
      - 0.0.0.0
      - --port
      - "8000"
      - --token-file
      - /data/token.txt
      - --make-token
      - --runs-dir
      - /data/runs
      - --speed
      - "1"
      # A real robot instead of the simulator (and map the device below):
      # - --serial
      # - /dev/ttyUSB0
    ports:
      # This machine only (http://127.0.0.1:8000/). To let other machines reach it (a
      # laptop at the arena, a tablet), publish it on every address instead -- anyone who
      # can reach the port then needs the token to drive the robot:
      #   - "8000:8000"
      - "127.0.0.1:8000:8000"
    volumes:
      - pathfinder-data:/data
    # Serial robot: pass the USB serial adapter into the container.
    # devices:
    #   - /dev/ttyUSB0:/dev/ttyUSB0
    restart: unless-stopped

volumes:
  pathfinder-data:
