-- wrk script for bench/run: POSTs a JSON body read from a template file.
-- Usage: wrk ... -s wrk_post.lua URL -- TEMPLATE MODE BASE
--   TEMPLATE  file holding the request body with the placeholder @C@ for one coefficient
--   MODE      "distinct": every request gets its own coefficient (cache misses);
--             "repeat": every request is the same (cache hits after the first)
--   BASE      integer offset so that successive runs never repeat a coefficient
-- In "distinct" mode the coefficient of request k of thread t is the decimal "0.5" followed by
-- the 13 digits of BASE + t*1e7 + k, zero-padded: distinct doubles across threads and runs
-- (runs pass BASE in steps of 1e8, a thread never reaches 1e7 requests).
--
-- wrk runs on the same cores as the server it loads, so the script does as little as it can
-- per request: the request text is made once around a fixed-width mark, and each request only
-- joins the two halves with its digits (an integer format, no float formatting, no header
-- table walk). The bytes sent are the same as wrk.format would make for the same body.

local next_id = 0

function setup(thread)
  thread:set("tid", next_id)
  next_id = next_id + 1
end

local MARK = "@@@@@@@@@@@@@" -- as wide as the 13 digits that replace it

local mode, base, counter, fixed, pre, post

local function format_request(body)
  return wrk.format("POST", nil, {["Content-Type"] = "application/json"}, body)
end

function init(args)
  local f = assert(io.open(args[1], "r"))
  local template = f:read("*a")
  f:close()
  mode = args[2] or "distinct"
  base = tonumber(args[3] or "0")
  counter = 0
  fixed = format_request((template:gsub("@C@", "0.7")))
  local whole = format_request((template:gsub("@C@", "0.5" .. MARK)))
  local at = assert(whole:find(MARK, 1, true), "the template has no @C@")
  assert(not whole:find(MARK, at + #MARK, true), "the template has more than one @C@")
  pre = whole:sub(1, at - 1)
  post = whole:sub(at + #MARK)
end

function request()
  if mode == "repeat" then
    return fixed
  end
  counter = counter + 1
  return pre .. string.format("%013d", base + tid * 1e7 + counter) .. post
end
