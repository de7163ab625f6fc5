# The robot side of link v1. `make host` builds the host firmware (a pty and stand-in
# hardware, or Pathfinder's simulated world); `make test` runs the C unit tests and a
# short sanitizer fuzz of the decoder; `make fuzz FUZZ_ITERATIONS=N` a longer one.
# The MR32 build uses the course toolchain instead: see docs/firmware.md.

CC ?= cc
CSTD = -std=c99
WARN = -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Werror
CFLAGS ?= -O2 -g
BUILD = build
FUZZ_ITERATIONS ?= 200000
FUZZ_SEED ?= 1

CORE = src/crc16.c src/cobs.c src/messages.c src/framing.c src/link.c src/cycle.c
HOST = src/hal_host.c src/host_serial.c src/host_standin.c src/host_world.c
SAN = -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer

.PHONY: host test fuzz size clean

host: $(BUILD)/pathfinder-fw-host

$(BUILD):
	mkdir -p $(BUILD)

$(BUILD)/pathfinder-fw-host: $(CORE) $(HOST) src/*.h | $(BUILD)
	$(CC) $(CSTD) $(WARN) $(CFLAGS) -Isrc -o $@ $(CORE) $(HOST) -lm

$(BUILD)/unit-tests: $(CORE) tests/test_units.c tests/hal_fake.c tests/hal_fake.h src/*.h | $(BUILD)
	$(CC) $(CSTD) $(WARN) -O1 -g $(SAN) -Isrc -Itests -o $@ $(CORE) tests/test_units.c tests/hal_fake.c

$(BUILD)/fuzz-decoder: $(CORE) tests/fuzz_decoder.c tests/hal_fake.c tests/hal_fake.h src/*.h | $(BUILD)
	$(CC) $(CSTD) $(WARN) -O1 -g $(SAN) -Isrc -Itests -o $@ $(CORE) tests/fuzz_decoder.c tests/hal_fake.c

test: $(BUILD)/unit-tests $(BUILD)/fuzz-decoder
	$(BUILD)/unit-tests
	$(BUILD)/fuzz-decoder --iterations 20000 --seed $(FUZZ_SEED)

fuzz: $(BUILD)/fuzz-decoder
	$(BUILD)/fuzz-decoder --iterations $(FUZZ_ITERATIONS) --seed $(FUZZ_SEED)

# RAM and flash of the firmware proper (no host HAL), with the MR32's buffer sizes.
size: | $(BUILD)
	$(CC) $(CSTD) $(WARN) -Os -Isrc -c src/crc16.c -o $(BUILD)/crc16.o
	$(CC) $(CSTD) $(WARN) -Os -Isrc -c src/cobs.c -o $(BUILD)/cobs.o
	$(CC) $(CSTD) $(WARN) -Os -Isrc -c src/messages.c -o $(BUILD)/messages.o
	$(CC) $(CSTD) $(WARN) -Os -Isrc -c src/framing.c -o $(BUILD)/framing.o
	$(CC) $(CSTD) $(WARN) -Os -Isrc -c src/link.c -o $(BUILD)/link.o
	$(CC) $(CSTD) $(WARN) -Os -Isrc -c src/cycle.c -o $(BUILD)/cycle.o
	size $(BUILD)/crc16.o $(BUILD)/cobs.o $(BUILD)/messages.o $(BUILD)/framing.o $(BUILD)/link.o $(BUILD)/cycle.o
	printf '#include "firmware.h"\n#include <stdio.h>\nint main(void){printf("sizeof(firmware_t) = %%zu bytes (frame_decoder_t %%zu, link_state_t %%zu)\\n", sizeof(firmware_t), sizeof(frame_decoder_t), sizeof(link_state_t));return 0;}\n' > $(BUILD)/sizeof.c
	$(CC) $(CSTD) -Isrc -o $(BUILD)/sizeof $(BUILD)/sizeof.c && $(BUILD)/sizeof

clean:
	rm -rf $(BUILD)
