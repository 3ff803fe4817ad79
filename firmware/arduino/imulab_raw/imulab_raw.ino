// imulab_raw: stream an IMU to imulab as MotionCal `Raw:` lines and accept imulab's
// "Send Cal" calibration packet (the protocol: imulab's docs/connect.md). Not compiled in the
// imulab repository (it has no Arduino toolchain): build it with the Arduino IDE or
// arduino-cli and the libraries "Adafruit Unified Sensor", "Adafruit LSM6DS" and
// "Adafruit LIS3MDL" (with their dependency "Adafruit BusIO").
//
//   out  Raw:ax,ay,az,gx,gy,gz,mx,my,mz  integers: accel 1/8192 g, gyro 1/16 deg/s, mag 0.1 uT
//   in   68 bytes: 117, 84, 16 little-endian floats, CRC-16/MODBUS low byte first
//   out  Cal1: (10 numbers) and Cal2: (9 numbers): the stored calibration, after each packet

#include <Adafruit_Sensor.h>

// ---- Settings ------------------------------------------------------------------------------
#define IMULAB_BAUD 115200       // the Connect menu's default (native-USB boards ignore it)
#define IMULAB_RATE_HZ 100       // imulab times Raw: lines at 100 Hz: they carry no timestamps
#define IMULAB_CALIBRATED_RAW 0  // 1: Raw: carries calibrated values (for checking, see docs)
#define IMULAB_USE_EEPROM 0      // 1: keep the calibration across resets (68 bytes of EEPROM)
#define IMULAB_EEPROM_ADDR 0     // where those 68 bytes start

#if IMULAB_USE_EEPROM
#include <EEPROM.h>
#if defined(ESP32) || defined(ESP8266) || defined(ARDUINO_ARCH_RP2040)
#define IMULAB_EEPROM_IN_FLASH 1  // emulated in flash: needs EEPROM.begin() and commit()
#endif
#endif

// ---- Sensors: swap these for any Adafruit_Sensor accelerometer, gyroscope and magnetometer --
#include <Adafruit_LIS3MDL.h>
#include <Adafruit_LSM6DSOX.h>
Adafruit_LSM6DSOX lsm6ds;
Adafruit_LIS3MDL lis3mdl;
Adafruit_Sensor *accelerometer, *gyroscope, *magnetometer;

// ---- Calibration state, declared before the first function (where the IDE puts prototypes)
const uint8_t PACKET_LEN = 68;
struct Calibration {
  float accelOffset[3];  // m/s^2 (imulab sends 0)
  float gyroOffset[3];   // rad/s (imulab sends 0)
  float hardIron[3];     // uT
  float field;           // uT: |m_cal| after calibration
  float softIron[3][3];  // row-major, symmetric
};
// No correction until a packet arrives (MotionCal's start values).
Calibration cal = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, 50, {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
uint8_t rx[PACKET_LEN];  // the packet being received
uint8_t rxLen = 0;

bool beginSensors() {
  if (!lsm6ds.begin_I2C() || !lis3mdl.begin_I2C()) return false;
  accelerometer = lsm6ds.getAccelerometerSensor();
  gyroscope = lsm6ds.getGyroSensor();
  magnetometer = &lis3mdl;
  lsm6ds.setAccelRange(LSM6DS_ACCEL_RANGE_4_G);
  lsm6ds.setGyroRange(LSM6DS_GYRO_RANGE_500_DPS);
  lsm6ds.setAccelDataRate(LSM6DS_RATE_104_HZ);
  lsm6ds.setGyroDataRate(LSM6DS_RATE_104_HZ);
  lis3mdl.setRange(LIS3MDL_RANGE_4_GAUSS);
  // Faster than IMULAB_RATE_HZ, so that no reading is printed twice (sample-and-hold).
  lis3mdl.setDataRate(LIS3MDL_DATARATE_155_HZ);
  lis3mdl.setPerformanceMode(LIS3MDL_ULTRAHIGHMODE);
  lis3mdl.setOperationMode(LIS3MDL_CONTINUOUSMODE);
  return true;
}

// imulab takes all three sensors in one right-handed body frame and has no remap setting:
// align a magnetometer whose axes differ from the accelerometer's here. E.g. an MPU-9250's
// AK8963 (body = +y, +x, -z of the magnetometer):
//   float x = m[0]; m[0] = m[1]; m[1] = x; m[2] = -m[2];
void alignMag(float m[3]) { (void)m; }

// One byte of CRC-16/MODBUS (reflected polynomial 0xA001, start 0xFFFF), as in MotionCal and
// Adafruit_Sensor_Calibration. Over all 68 bytes of a valid packet (CRC included) it gives 0.
uint16_t crc16Update(uint16_t crc, uint8_t b) {
  crc ^= b;
  for (uint8_t i = 0; i < 8; i++) crc = (crc & 1) ? (crc >> 1) ^ 0xA001 : crc >> 1;
  return crc;
}

// A little-endian IEEE-754 float, whatever the CPU's byte order.
float floatAt(const uint8_t *p) {
  uint32_t u = (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) |
               ((uint32_t)p[3] << 24);
  float f;
  memcpy(&f, &u, sizeof f);
  return f;
}

// Bytes 0-1: 117, 84. Bytes 2-65: accel offsets x y z, gyro offsets x y z, hard iron x y z,
// field, soft iron xx yy zz xy xz yz. Bytes 66-67: CRC of bytes 0-65, low byte first.
bool decodePacket(const uint8_t *p, Calibration &c) {
  if (p[0] != 117 || p[1] != 84) return false;
  uint16_t crc = 0xFFFF;
  for (uint8_t i = 0; i < PACKET_LEN; i++) crc = crc16Update(crc, p[i]);
  if (crc != 0) return false;
  float f[16];
  for (uint8_t i = 0; i < 16; i++) f[i] = floatAt(p + 2 + 4 * i);
  for (uint8_t i = 0; i < 3; i++) {
    c.accelOffset[i] = f[i];
    c.gyroOffset[i] = f[3 + i];
    c.hardIron[i] = f[6 + i];
    c.softIron[i][i] = f[10 + i];
  }
  c.field = f[9];
  c.softIron[0][1] = c.softIron[1][0] = f[13];
  c.softIron[0][2] = c.softIron[2][0] = f[14];
  c.softIron[1][2] = c.softIron[2][1] = f[15];
  return true;
}

void printValues(const __FlashStringHelper *tag, const float *v, uint8_t n, uint8_t decimals) {
  Serial.print(tag);
  for (uint8_t i = 0; i < n; i++) {
    Serial.print(v[i], decimals);
    Serial.print(i + 1 < n ? "," : "\r\n");
  }
}

// The echo imulab compares with what it sent: 3 decimals in Cal1:, 4 in Cal2: (imulab rounds
// what it sends to exactly these decimals, so a faithful echo always matches).
void printCalibration() {
  const float cal1[10] = {cal.accelOffset[0], cal.accelOffset[1], cal.accelOffset[2],
                          cal.gyroOffset[0],  cal.gyroOffset[1],  cal.gyroOffset[2],
                          cal.hardIron[0],    cal.hardIron[1],    cal.hardIron[2], cal.field};
  printValues(F("Cal1:"), cal1, 10, 3);
  printValues(F("Cal2:"), &cal.softIron[0][0], 9, 4);  // row by row
}

#if IMULAB_USE_EEPROM
// The accepted packet itself is stored; at the next start its CRC is checked again.
void saveCalibration(const uint8_t *p) {
  for (uint8_t i = 0; i < PACKET_LEN; i++) EEPROM.write(IMULAB_EEPROM_ADDR + i, p[i]);
#ifdef IMULAB_EEPROM_IN_FLASH
  EEPROM.commit();
#endif
}
void loadCalibration() {
#ifdef IMULAB_EEPROM_IN_FLASH
  EEPROM.begin(IMULAB_EEPROM_ADDR + PACKET_LEN);
#endif
  uint8_t p[PACKET_LEN];
  for (uint8_t i = 0; i < PACKET_LEN; i++) p[i] = EEPROM.read(IMULAB_EEPROM_ADDR + i);
  Calibration c;
  if (decodePacket(p, c)) cal = c;
}
#else
void saveCalibration(const uint8_t *p) { (void)p; }
void loadCalibration() {}
#endif

// One byte from the host: wait for 117, 84, collect 68 bytes, check them. After a bad packet,
// start again at a later 117, 84 among its bytes (the real packet may have begun there).
void receiveByte(uint8_t b) {
  if (rxLen == 0 && b != 117) return;
  if (rxLen == 1 && b != 84) {  // a second 117 may start the packet
    rxLen = (b == 117) ? 1 : 0;
    return;
  }
  rx[rxLen++] = b;
  if (rxLen < PACKET_LEN) return;
  Calibration c;
  if (decodePacket(rx, c)) {
    cal = c;
    saveCalibration(rx);
    printCalibration();
    rxLen = 0;
    return;
  }
  Serial.println(F("imulab_raw: calibration packet rejected (bad CRC)"));
  uint8_t s = 1;
  while (s < PACKET_LEN && !(rx[s] == 117 && (s == PACKET_LEN - 1 || rx[s + 1] == 84))) s++;
  rxLen = PACKET_LEN - s;
  memmove(rx, rx + s, rxLen);
}

// Adafruit_Sensor_Calibration's model: offsets subtracted from the accelerometer and gyroscope;
// m_cal = softIron * (m_raw - hardIron) for the magnetometer, the model imulab fits (uT).
void applyCalibration(float a[3], float g[3], float m[3]) {
  const float d[3] = {m[0] - cal.hardIron[0], m[1] - cal.hardIron[1], m[2] - cal.hardIron[2]};
  for (uint8_t i = 0; i < 3; i++) {
    a[i] -= cal.accelOffset[i];
    g[i] -= cal.gyroOffset[i];
    m[i] = cal.softIron[i][0] * d[0] + cal.softIron[i][1] * d[1] + cal.softIron[i][2] * d[2];
  }
}

long toCounts(float v) { return (long)(v < 0 ? v - 0.5f : v + 0.5f); }  // nearest integer

const uint32_t PERIOD_US = 1000000UL / IMULAB_RATE_HZ;
uint32_t nextUs = 0;

void setup() {
  Serial.begin(IMULAB_BAUD);
  while (!Serial && millis() < 3000) {}  // native USB: give the host a moment to open the port
  loadCalibration();
  while (!beginSensors()) {
    Serial.println(F("imulab_raw: sensors not found, check the wiring"));
    delay(1000);
  }
  printCalibration();  // what is stored, for the console
  nextUs = micros();
}

void loop() {
  while (Serial.available() > 0) receiveByte((uint8_t)Serial.read());
  uint32_t now = micros();
  if ((int32_t)(now - nextUs) < 0) return;
  nextUs += PERIOD_US;
  if ((int32_t)(now - nextUs) > (int32_t)PERIOD_US) nextUs = now + PERIOD_US;  // fell behind

  sensors_event_t a, g, m;
  accelerometer->getEvent(&a);  // m/s^2
  gyroscope->getEvent(&g);      // rad/s
  magnetometer->getEvent(&m);   // uT
  float acc[3] = {a.acceleration.x, a.acceleration.y, a.acceleration.z};
  float gyr[3] = {g.gyro.x, g.gyro.y, g.gyro.z};
  float mag[3] = {m.magnetic.x, m.magnetic.y, m.magnetic.z};
  alignMag(mag);
  if (IMULAB_CALIBRATED_RAW) applyCalibration(acc, gyr, mag);

  const float accel = 8192.0f / SENSORS_GRAVITY_STANDARD;  // counts per m/s^2 (1/8192 g)
  const float gyro = 16.0f * SENSORS_RADS_TO_DPS;          // counts per rad/s (1/16 deg/s)
  char line[112];
  snprintf(line, sizeof line, "Raw:%ld,%ld,%ld,%ld,%ld,%ld,%ld,%ld,%ld",
           toCounts(acc[0] * accel), toCounts(acc[1] * accel), toCounts(acc[2] * accel),
           toCounts(gyr[0] * gyro), toCounts(gyr[1] * gyro), toCounts(gyr[2] * gyro),
           toCounts(mag[0] * 10), toCounts(mag[1] * 10), toCounts(mag[2] * 10));
  Serial.println(line);
}
