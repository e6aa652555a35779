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
// Integrity: every line, both ways, ends in " *HHHH", the CRC-16/CCITT-FALSE of the characters
// before it in upper-case hex; a line whose check is missing or wrong is refused whole
// (ERR - CHECK), so bytes lost in a full receive buffer never splice into a command.
// Watchdog: with outputs attached, if no valid command arrives for watchdog_ms the targets are
// set to the present outputs (the servos hold where they are) and "# WATCHDOG hold ..." is sent.

#include <avr/interrupt.h>
#include <avr/io.h>

#define FIRMWARE_NAME "rrr_servo"
#define FIRMWARE_VERSION "2.0.0"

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
const uint8_t CHECK_LENGTH = 6;  // " *HHHH"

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

static uint16_t crc16_update(uint16_t crc, uint8_t byte) {
  crc ^= (uint16_t)byte << 8;
  for (uint8_t bit = 0; bit < 8; bit++) crc = (crc & 0x8000) ? (crc << 1) ^ 0x1021 : crc << 1;
  return crc;
}

// Serial, with the CRC of the line being written kept as it goes; end_line() closes it.
class CheckedSerial : public Print {
 public:
  uint16_t crc = 0xFFFF;
  size_t write(uint8_t byte) override {
    crc = crc16_update(crc, byte);
    return Serial.write(byte);
  }
  void end_line() {
    Serial.write(' ');
    Serial.write('*');
    for (int8_t shift = 12; shift >= 0; shift -= 4) {
      uint8_t digit = (crc >> shift) & 0xF;
      Serial.write(digit < 10 ? '0' + digit : 'A' + digit - 10);
    }
    Serial.write('\n');
    crc = 0xFFFF;
  }
};
CheckedSerial out;

static void reply_ok(uint16_t seq, char command) {
  out.print(F("OK "));
  out.print(seq);
  out.print(' ');
  out.print(command);
}

static void reply_error(int32_t seq, const __FlashStringHelper *code) {
  out.print(F("ERR "));
  if (seq < 0) {
    out.print('-');
  } else {
    out.print((uint16_t)seq);
  }
  out.print(' ');
  out.print(code);
  out.print(' ');
}

static void print_values(const volatile uint32_t *values_q8) {
  uint16_t us[CHANNEL_COUNT];
  cli();
  for (uint8_t i = 0; i < CHANNEL_COUNT; i++) us[i] = q8_to_us(values_q8[i]);
  sei();
  for (uint8_t i = 0; i < CHANNEL_COUNT; i++) {
    out.print(' ');
    out.print(us[i]);
  }
}

static void refuse_range(uint16_t seq, uint8_t arg, int32_t value, uint16_t lo, uint16_t hi) {
  reply_error(seq, F("RANGE"));
  out.print(F("value "));
  out.print(arg);
  out.print(F(" is "));
  out.print(value);
  out.print(F(", allowed "));
  out.print(lo);
  out.print(F(".."));
  out.print(hi);
  out.end_line();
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
    out.print(F("expected "));
    out.print(count);
    out.print(F(" values, got "));
    out.print(argc - 2);
    out.end_line();
    return false;
  }
  for (uint8_t i = 0; i < count; i++) {
    int32_t value = parse_u16(args[2 + i]);
    if (value < 0) {
      reply_error(seq, F("SYNTAX"));
      out.print(F("value "));
      out.print(i + 1);
      out.print(F(" is not an integer 0..65535"));
      out.end_line();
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
    out.print(F("H takes no values"));
    out.end_line();
    return false;
  }
  reply_ok(seq, 'H');
  out.print(F(" " FIRMWARE_NAME " " FIRMWARE_VERSION " "));
  out.print(CHANNEL_COUNT);
  out.print(' ');
  out.print(PULSE_MIN_US);
  out.print(' ');
  out.print(PULSE_MAX_US);
  out.print(' ');
  out.print(FRAME_US);
  out.end_line();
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
    out.print(' ');
    out.print(us[i]);
  }
  print_values(output_q8);
  out.end_line();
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
    out.print(' ');
    out.print(rate[i]);
  }
  out.end_line();
  return true;
}

static bool command_watchdog(uint16_t seq, char *args[], uint8_t argc) {
  uint16_t ms[1];
  if (!parse_values(seq, args, argc, 1, 0, WATCHDOG_MAX_MS, ms)) return false;
  watchdog_ms = ms[0];
  reply_ok(seq, 'W');
  out.print(' ');
  out.print(watchdog_ms);
  out.end_line();
  return true;
}

static bool command_no_values(uint16_t seq, char command, uint8_t argc) {
  if (argc != 2) {
    reply_error(seq, F("SYNTAX"));
    out.print(command);
    out.print(F(" takes no values"));
    out.end_line();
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
    out.print(' ');
    out.print(attached_mask);
    out.print(' ');
    out.print(watchdog_tripped ? 1 : 0);
  }
  out.end_line();
  return true;
}

static void handle_line(char *text) {
  char *args[ARG_MAX + 1];
  uint8_t argc = split(text, args);
  if (argc == 0) return;  // blank line: ignored
  int32_t seq = argc >= 2 ? parse_u16(args[1]) : -1;
  if (seq < 0) {
    reply_error(-1, F("SYNTAX"));
    out.print(F("expected <command> <seq 0..65535> [values]"));
    out.end_line();
    return;
  }
  if (argc > ARG_MAX) {
    reply_error(seq, F("SYNTAX"));
    out.print(F("too many values"));
    out.end_line();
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
      out.print(F("commands are H T R W Q S D"));
      out.end_line();
  }
  if (valid) {
    last_valid_ms = millis();
    watchdog_tripped = false;
  }
}

// True for a line of spaces only (ignored, as blank lines are).
static bool is_blank(const char *text, uint8_t length) {
  for (uint8_t i = 0; i < length; i++) {
    if (text[i] != ' ') return false;
  }
  return true;
}

// True when the line ends in " *HHHH" and HHHH is the CRC-16 of the characters before it;
// the check is then cut off the line.
static bool strip_check(char *text, uint8_t length) {
  if (length < CHECK_LENGTH) return false;
  char *check = text + length - CHECK_LENGTH;
  if (check[0] != ' ' || check[1] != '*') return false;
  uint16_t crc = 0xFFFF, given = 0;
  for (char *c = text; c < check; c++) crc = crc16_update(crc, (uint8_t)*c);
  for (uint8_t i = 2; i < CHECK_LENGTH; i++) {
    char d = check[i];
    uint8_t digit;
    if (d >= '0' && d <= '9') {
      digit = d - '0';
    } else if (d >= 'A' && d <= 'F') {
      digit = d - 'A' + 10;
    } else {
      return false;
    }
    given = (given << 4) | digit;
  }
  *check = '\0';
  return given == crc;
}

static void check_watchdog() {
  if (watchdog_ms == 0 || watchdog_tripped || attached_mask == 0) return;
  if ((uint32_t)(millis() - last_valid_ms) < watchdog_ms) return;
  watchdog_tripped = true;
  cli();
  for (uint8_t i = 0; i < CHANNEL_COUNT; i++) target_q8[i] = output_q8[i];
  sei();
  out.print(F("# WATCHDOG hold"));
  print_values(output_q8);
  out.end_line();
}

void setup() {
  Serial.begin(115200);
  start_pulse_timer();
  out.print(F("# " FIRMWARE_NAME " " FIRMWARE_VERSION " ready"));
  out.end_line();
}

void loop() {
  while (Serial.available() > 0) {
    char c = (char)Serial.read();
    if (c == '\r') continue;
    if (c == '\n') {
      if (line_overflow) {
        reply_error(-1, F("TOOLONG"));
        out.print(F("lines are at most 47 characters"));
        out.end_line();
      } else {
        line[line_length] = '\0';
        if (is_blank(line, line_length)) {
          // blank line: ignored
        } else if (strip_check(line, line_length)) {
          handle_line(line);
        } else {
          reply_error(-1, F("CHECK"));
          out.print(F("line check missing or wrong"));
          out.end_line();
        }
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
