"""The v1 rotation endpoints (placeholder until the routes land)."""

from fastapi import APIRouter

router = APIRouter(prefix="/v1")
