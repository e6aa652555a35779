// rrr_servo: three hobby servos of the 3-RRR prototype, driven over a line protocol.
//
// Board: Arduino UNO (ATmega328P, 16 MHz). Servos: limb 1 on D9 (PB1), limb 2 on D10 (PB2),
// limb 3 on D11 (PB3). Serial: 115200 baud, 8N1, ASCII lines ending in '\n'.
// The protocol (commands, replies, errors, flow control) is specified in docs/servo-protocol.md.
//
// Pulses: Timer1 runs free at 2 ticks per microsecond (prescaler 8). One compare interrupt
// (OCR1A) sequences the channels: pulse 1, pulse 2, pulse 3 back to back, then a gap up to the
// end of the 20 ms frame. Each compare time is the previous one plus a width, so the widths do
// not drift; interrupt latency (serial, millis) only jitters single edges by a few microseconds.
//
// Motion: the output of each channel walks towards its target by at most rate * 20 ms per frame
// (rate in microseconds of pulse per second, default 667 us/s = 60 deg/s for 2000 us per 180 deg).
// Watchdog: with outputs attached, if no valid command arrives for watchdog_ms the targets are
// set to the present outputs (the servos hold where they are) and "# WATCHDOG hold ..." is sent.

#include <avr/interrupt.h>
#include <avr/io.h>

#define FIRMWARE_NAME "rrr_servo"
#define FIRMWARE_VERSION "1.0.0"

const uint8_t CHANNEL_COUNT = 3;
const uint16_t PULSE_MIN_US = 500;
const uint16_t PULSE_MAX_US = 2500;
const uint16_t FRAME_US = 20000;
const uint16_t FRAMES_PER_SECOND = 1000000UL / FRAME_US;  // 50
const uint16_t TICKS_PER_US = 2;                           // 16 MHz / prescaler 8
const uint16_t RATE_DEFAULT_US_PER_S = 667;
const uint16_t WATCHDOG_DEFAULT_MS = 1000;
const uint16_t WATCHDOG_MAX_MS = 60000;
const uint8_t LINE_MAX = 47;  // characters before '\n'; the UNO's RX buffer holds 64 bytes
const uint8_t ARG_MAX = 6;    // command letter, sequence number, up to 4 values

const uint8_t PIN_MASK[CHANNEL_COUNT] = {_BV(PB1), _BV(PB2), _BV(PB3)};
const uint8_t ALL_PINS = _BV(PB1) | _BV(PB2) | _BV(PB3);

// Shared with the timer interrupt; positions and targets are in 1/256 us (Q8).
volatile uint32_t target_q8[CHANNEL_COUNT];
volatile uint32_t output_q8[CHANNEL_COUNT];
volatile uint32_t step_q8[CHANNEL_COUNT];  // largest change of the output per frame
volatile uint16_t width_ticks[CHANNEL_COUNT];
volatile uint8_t attached_mask = 0;
// Set by the first T after reset and kept through D: a detached output still remembers
// where it was, so the next T is rate-limited from there rather than jumping.
bool position_known = false;
volatile uint8_t slot = CHANNEL_COUNT;  // 0..2: pulse of that channel running, 3: frame gap
volatile uint8_t next_high_bits = 0;    // PORTB servo bits to set at the next compare match
volatile uint16_t frame_start_ticks = 0;

uint16_t watchdog_ms = WATCHDOG_DEFAULT_MS;
uint32_t last_valid_ms = 0;
bool watchdog_tripped = false;

char line[LINE_MAX + 1];
uint8_t line_length = 0;
bool line_overflow = false;

static uint32_t step_for_rate(uint16_t rate_us_per_s) {
  return ((uint32_t)rate_us_per_s << 8) / FRAMES_PER_SECOND;
}

static uint16_t q8_to_us(uint32_t value_q8) { return (uint16_t)((value_q8 + 128) >> 8); }

// Moves each output one rate-limited step towards its target; runs once per frame.
static void advance_outputs() {
  for (uint8_t i = 0; i < CHANNEL_COUNT; i++) {
    uint32_t out = output_q8[i];
    uint32_t target = target_q8[i];
    uint32_t step = step_q8[i];
    if (out < target) {
      out = (target - out > step) ? out + step : target;
    } else if (out > target) {
      out = (out - target > step) ? out - step : target;
    }
    output_q8[i] = out;
    width_ticks[i] = (uint16_t)((out * TICKS_PER_US + 128) >> 8);
  }
}

// Every edge is written first thing, in one store, so rising and falling edges see the same
// latency and the widths come out exact (up to jitter from other interrupts).
ISR(TIMER1_COMPA_vect) {
  PORTB = (PORTB & ~ALL_PINS) | next_high_bits;
  uint8_t now = (slot + 1) & 3;
  slot = now;
  if (now == 0) frame_start_ticks = OCR1A;
  if (now < CHANNEL_COUNT) {
    OCR1A += width_ticks[now];
    uint8_t next = now + 1;
    next_high_bits = (next < CHANNEL_COUNT && (attached_mask & _BV(next))) ? PIN_MASK[next] : 0;
  } else {
    OCR1A = frame_start_ticks + FRAME_US * TICKS_PER_US;
    advance_outputs();
    next_high_bits = (attached_mask & 1) ? PIN_MASK[0] : 0;
  }
}

static void start_pulse_timer() {
  for (uint8_t i = 0; i < CHANNEL_COUNT; i++) {
    target_q8[i] = output_q8[i] = (uint32_t)1500 << 8;
    step_q8[i] = step_for_rate(RATE_DEFAULT_US_PER_S);
    width_ticks[i] = 1500 * TICKS_PER_US;
  }
  PORTB &= ~ALL_PINS;
  DDRB |= ALL_PINS;
  cli();
  TCCR1A = 0;  // normal mode, OC1A/OC1B disconnected (the core set up PWM here)
  TCCR1B = _BV(CS11);
  TCNT1 = 0;
  OCR1A = 1000;
  TIFR1 = _BV(OCF1A);
  TIMSK1 = _BV(OCIE1A);
  sei();
}

// ---- replies -------------------------------------------------------------------------------

static void reply_ok(uint16_t seq, char command) {
  Serial.print(F("OK "));
  Serial.print(seq);
  Serial.print(' ');
  Serial.print(command);
}

static void reply_error(int32_t seq, const __FlashStringHelper *code) {
  Serial.print(F("ERR "));
  if (seq < 0) {
    Serial.print('-');
  } else {
    Serial.print((uint16_t)seq);
  }
  Serial.print(' ');
  Serial.print(code);
  Serial.print(' ');
}

static void print_values(const volatile uint32_t *values_q8) {
  uint16_t us[CHANNEL_COUNT];
  cli();
  for (uint8_t i = 0; i < CHANNEL_COUNT; i++) us[i] = q8_to_us(values_q8[i]);
  sei();
  for (uint8_t i = 0; i < CHANNEL_COUNT; i++) {
    Serial.print(' ');
    Serial.print(us[i]);
  }
}

static void refuse_range(uint16_t seq, uint8_t arg, int32_t value, uint16_t lo, uint16_t hi) {
  reply_error(seq, F("RANGE"));
  Serial.print(F("value "));
  Serial.print(arg);
  Serial.print(F(" is "));
  Serial.print(value);
  Serial.print(F(", allowed "));
  Serial.print(lo);
  Serial.print(F(".."));
  Serial.print(hi);
  Serial.print('\n');
}

// ---- parsing -------------------------------------------------------------------------------

// Parses a decimal 0..65535 without sign; returns -1 if `text` is not such a number.
static int32_t parse_u16(const char *text) {
  if (*text == '\0') return -1;
  int32_t value = 0;
  for (uint8_t n = 0; *text; text++, n++) {
    if (*text < '0' || *text > '9' || n >= 5) return -1;
    value = value * 10 + (*text - '0');
  }
  return value <= 65535 ? value : -1;
}

static uint8_t split(char *text, char *args[]) {
  uint8_t count = 0;
  while (*text) {
    while (*text == ' ') *text++ = '\0';
    if (!*text) break;
    if (count == ARG_MAX) return ARG_MAX + 1;
    args[count++] = text;
    while (*text && *text != ' ') text++;
  }
  return count;
}

// Parses `count` values args[2..] into `values`; on failure replies and returns false.
static bool parse_values(uint16_t seq, char *args[], uint8_t argc, uint8_t count,
                         uint16_t lo, uint16_t hi, uint16_t values[]) {
  if (argc != 2 + count) {
    reply_error(seq, F("SYNTAX"));
    Serial.print(F("expected "));
    Serial.print(count);
    Serial.print(F(" values, got "));
    Serial.print(argc - 2);
    Serial.print('\n');
    return false;
  }
  for (uint8_t i = 0; i < count; i++) {
    int32_t value = parse_u16(args[2 + i]);
    if (value < 0) {
      reply_error(seq, F("SYNTAX"));
      Serial.print(F("value "));
      Serial.print(i + 1);
      Serial.print(F(" is not an integer 0..65535\n"));
      return false;
    }
    if (value < lo || value > hi) {
      refuse_range(seq, i + 1, value, lo, hi);
      return false;
    }
    values[i] = (uint16_t)value;
  }
  return true;
}

// ---- commands ------------------------------------------------------------------------------

static bool command_hello(uint16_t seq, uint8_t argc) {
  if (argc != 2) {
    reply_error(seq, F("SYNTAX"));
    Serial.print(F("H takes no values\n"));
    return false;
  }
  reply_ok(seq, 'H');
  Serial.print(F(" " FIRMWARE_NAME " " FIRMWARE_VERSION " "));
  Serial.print(CHANNEL_COUNT);
  Serial.print(' ');
  Serial.print(PULSE_MIN_US);
  Serial.print(' ');
  Serial.print(PULSE_MAX_US);
  Serial.print(' ');
  Serial.print(FRAME_US);
  Serial.print('\n');
  return true;
}

static bool command_target(uint16_t seq, char *args[], uint8_t argc) {
  uint16_t us[CHANNEL_COUNT];
  if (!parse_values(seq, args, argc, CHANNEL_COUNT, PULSE_MIN_US, PULSE_MAX_US, us)) return false;
  cli();
  for (uint8_t i = 0; i < CHANNEL_COUNT; i++) {
    target_q8[i] = (uint32_t)us[i] << 8;
    if (!position_known) {  // position unknown: the first target after reset is taken at once
      output_q8[i] = target_q8[i];
      width_ticks[i] = us[i] * TICKS_PER_US;
    }
  }
  attached_mask = _BV(CHANNEL_COUNT) - 1;
  position_known = true;
  sei();
  reply_ok(seq, 'T');
  for (uint8_t i = 0; i < CHANNEL_COUNT; i++) {
    Serial.print(' ');
    Serial.print(us[i]);
  }
  print_values(output_q8);
  Serial.print('\n');
  return true;
}

static bool command_rate(uint16_t seq, char *args[], uint8_t argc) {
  uint16_t rate[CHANNEL_COUNT];
  if (!parse_values(seq, args, argc, CHANNEL_COUNT, 1, 65535, rate)) return false;
  cli();
  for (uint8_t i = 0; i < CHANNEL_COUNT; i++) step_q8[i] = step_for_rate(rate[i]);
  sei();
  reply_ok(seq, 'R');
  for (uint8_t i = 0; i < CHANNEL_COUNT; i++) {
    Serial.print(' ');
    Serial.print(rate[i]);
  }
  Serial.print('\n');
  return true;
}

static bool command_watchdog(uint16_t seq, char *args[], uint8_t argc) {
  uint16_t ms[1];
  if (!parse_values(seq, args, argc, 1, 0, WATCHDOG_MAX_MS, ms)) return false;
  watchdog_ms = ms[0];
  reply_ok(seq, 'W');
  Serial.print(' ');
  Serial.print(watchdog_ms);
  Serial.print('\n');
  return true;
}

static bool command_no_values(uint16_t seq, char command, uint8_t argc) {
  if (argc != 2) {
    reply_error(seq, F("SYNTAX"));
    Serial.print(command);
    Serial.print(F(" takes no values\n"));
    return false;
  }
  if (command == 'S') {
    cli();
    for (uint8_t i = 0; i < CHANNEL_COUNT; i++) target_q8[i] = output_q8[i];
    sei();
  } else if (command == 'D') {
    cli();
    // hold the targets where the pulses stop, so a later T resumes from the outputs
    for (uint8_t i = 0; i < CHANNEL_COUNT; i++) target_q8[i] = output_q8[i];
    attached_mask = 0;
    sei();
  }
  reply_ok(seq, command);
  if (command != 'D') {
    if (command == 'Q') print_values(target_q8);
    print_values(output_q8);
  }
  if (command == 'Q') {
    Serial.print(' ');
    Serial.print(attached_mask);
    Serial.print(' ');
    Serial.print(watchdog_tripped ? 1 : 0);
  }
  Serial.print('\n');
  return true;
}

static void handle_line(char *text) {
  char *args[ARG_MAX + 1];
  uint8_t argc = split(text, args);
  if (argc == 0) return;  // blank line: ignored
  int32_t seq = argc >= 2 ? parse_u16(args[1]) : -1;
  if (seq < 0) {
    reply_error(-1, F("SYNTAX"));
    Serial.print(F("expected <command> <seq 0..65535> [values]\n"));
    return;
  }
  if (argc > ARG_MAX) {
    reply_error(seq, F("SYNTAX"));
    Serial.print(F("too many values\n"));
    return;
  }
  bool valid = false;
  char command = args[0][1] == '\0' ? args[0][0] : '?';
  switch (command) {
    case 'H': valid = command_hello(seq, argc); break;
    case 'T': valid = command_target(seq, args, argc); break;
    case 'R': valid = command_rate(seq, args, argc); break;
    case 'W': valid = command_watchdog(seq, args, argc); break;
    case 'Q':
    case 'S':
    case 'D': valid = command_no_values(seq, command, argc); break;
    default:
      reply_error(seq, F("UNKNOWN"));
      Serial.print(F("commands are H T R W Q S D\n"));
  }
  if (valid) {
    last_valid_ms = millis();
    watchdog_tripped = false;
  }
}

static void check_watchdog() {
  if (watchdog_ms == 0 || watchdog_tripped || attached_mask == 0) return;
  if ((uint32_t)(millis() - last_valid_ms) < watchdog_ms) return;
  watchdog_tripped = true;
  cli();
  for (uint8_t i = 0; i < CHANNEL_COUNT; i++) target_q8[i] = output_q8[i];
  sei();
  Serial.print(F("# WATCHDOG hold"));
  print_values(output_q8);
  Serial.print('\n');
}

void setup() {
  Serial.begin(115200);
  start_pulse_timer();
  Serial.print(F("# " FIRMWARE_NAME " " FIRMWARE_VERSION " ready\n"));
}

void loop() {
  while (Serial.available() > 0) {
    char c = (char)Serial.read();
    if (c == '\r') continue;
    if (c == '\n') {
      if (line_overflow) {
        reply_error(-1, F("TOOLONG"));
        Serial.print(F("lines are at most 47 characters\n"));
      } else {
        line[line_length] = '\0';
        handle_line(line);
      }
      line_length = 0;
      line_overflow = false;
    } else if (line_length < LINE_MAX) {
      line[line_length++] = c;
    } else {
      line_overflow = true;
    }
  }
  check_watchdog();
}
