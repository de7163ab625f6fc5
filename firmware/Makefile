# The robot side of link v1. `make host` builds the host firmware (a pty and stand-in
# hardware, or Pathfinder's simulated world); `make test` runs the C unit tests and a
# short sanitizer fuzz of the decoder; `make fuzz FUZZ_ITERATIONS=N` a longer one.
# The MR32 build uses the course toolchain instead: see docs/firmware.md.

CC ?= cc
CSTD = -std=c99
# The tests and checks treat warnings as errors; the host build a user makes does not,
# so another compiler's new warning never stops anyone building it.
WARN = -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
STRICT = $(WARN) -Werror
CFLAGS ?= -O2 -g
BUILD = build
FUZZ_ITERATIONS ?= 200000
FUZZ_SEED ?= 1

CORE = src/crc16.c src/cobs.c src/messages.c src/framing.c src/link.c src/cycle.c
HOST = src/hal_host.c src/host_serial.c src/host_standin.c src/host_world.c
SAN = -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer

.PHONY: host test fuzz size mr32-check bench clean

host: $(BUILD)/pathfinder-fw-host

$(BUILD):
	mkdir -p $(BUILD)

$(BUILD)/pathfinder-fw-host: $(CORE) $(HOST) src/*.h | $(BUILD)
	$(CC) $(CSTD) $(WARN) $(CFLAGS) -Isrc -o $@ $(CORE) $(HOST) -lm

$(BUILD)/unit-tests: $(CORE) tests/test_units.c tests/hal_fake.c tests/hal_fake.h src/*.h | $(BUILD)
	$(CC) $(CSTD) $(STRICT) -O1 -g $(SAN) -Isrc -Itests -o $@ $(CORE) tests/test_units.c tests/hal_fake.c

$(BUILD)/fuzz-decoder: $(CORE) tests/fuzz_decoder.c tests/hal_fake.c tests/hal_fake.h src/*.h | $(BUILD)
	$(CC) $(CSTD) $(STRICT) -O1 -g $(SAN) -Isrc -Itests -o $@ $(CORE) tests/fuzz_decoder.c tests/hal_fake.c

test: $(BUILD)/unit-tests $(BUILD)/fuzz-decoder
	$(CC) $(CSTD) $(STRICT) -fsyntax-only -Isrc $(HOST)
	$(BUILD)/unit-tests
	$(BUILD)/fuzz-decoder --iterations 20000 --seed $(FUZZ_SEED)

fuzz: $(BUILD)/fuzz-decoder
	$(BUILD)/fuzz-decoder --iterations $(FUZZ_ITERATIONS) --seed $(FUZZ_SEED)

$(BUILD)/bench-cycle: $(CORE) tests/bench_cycle.c tests/hal_fake.c tests/hal_fake.h src/*.h | $(BUILD)
	$(CC) $(CSTD) $(WARN) -O2 -Isrc -Itests -o $@ $(CORE) tests/bench_cycle.c tests/hal_fake.c

bench: $(BUILD)/bench-cycle
	$(BUILD)/bench-cycle

# RAM and flash of the robot's firmware: the core and hal_mr32.c (against the stub
# declarations), compiled for this machine with the robot's buffer sizes; -fstack-usage
# gives each function's stack frame.
SIZE_OBJ = $(patsubst src/%.c,$(BUILD)/size/%.o,$(CORE) src/hal_mr32.c)
$(BUILD)/size/%.o: src/%.c src/*.h | $(BUILD)
	@mkdir -p $(BUILD)/size
	$(CC) $(CSTD) $(WARN) -Os -fstack-usage -Isrc -Itests/mr32_stub -c $< -o $@

size: $(SIZE_OBJ)
	size $(SIZE_OBJ)
	@printf '#include "firmware.h"\n#include <stdio.h>\nint main(void){printf("sizeof(firmware_t) = %%zu bytes (frame_decoder_t %%zu, link_state_t %%zu)\\n", sizeof(firmware_t), sizeof(frame_decoder_t), sizeof(link_state_t));return 0;}\n' > $(BUILD)/size/sizeof.c
	@$(CC) $(CSTD) -Isrc -o $(BUILD)/size/sizeof $(BUILD)/size/sizeof.c && $(BUILD)/size/sizeof
	@echo "largest stack frames (bytes):" && cat $(BUILD)/size/*.su | sort -t'	' -k2 -n -r | head -8

# hal_mr32.c cannot be built here; this compiles it against declarations of the mr32
# library and PIC32 registers it uses, to catch C mistakes before the robot does.
mr32-check:
	$(CC) $(CSTD) $(STRICT) -fsyntax-only -Isrc -Itests/mr32_stub src/hal_mr32.c

clean:
	rm -rf $(BUILD)
